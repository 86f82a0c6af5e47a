// SPDX-License-Identifier: GPL-3.0-or-later
// A scan session's session.json (common/io/session_file.h). Whatever parses must also
// survive its own round trip: what the device writes back after a resume is what it read.
#include <cstdlib>

#include "common/base/json_util.h"
#include "common/io/session_file.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sherd::fuzz::Expect([&] {
    const auto file = sherd::SessionFile::FromJson(sherd::ParseJsonText(sherd::fuzz::Text(data, size), "session.json"),
                                                   "session.json");
    const nlohmann::json once = file.ToJson();
    if (sherd::SessionFile::FromJson(once, "written").ToJson() != once) std::abort();
  });
  return 0;
}
