// SPDX-License-Identifier: GPL-3.0-or-later
// A raw capture's pattern manifest (RAW_DIR/patterns.json), as `sherd decode` reads it.
#include <nlohmann/json.hpp>

#include "common/sl/patterns.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto j = nlohmann::json::parse(sherd::fuzz::Text(data, size), nullptr, false);
  if (j.is_discarded()) return 0;  // not JSON: the JSON library's own business
  sherd::fuzz::Expect([&] { sherd::PatternSet::FromManifest(j, "fuzz.json"); });
  return 0;
}
