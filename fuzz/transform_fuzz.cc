// SPDX-License-Identifier: GPL-3.0-or-later
// A transform file (`sherd align --init`, and what `sherd align` writes).
#include "fuzz/fuzz_util.h"
#include "common/io/transform_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sherd::fuzz::Expect([&] { sherd::ParseTransformFile(sherd::fuzz::Text(data, size), "fuzz.json"); });
  return 0;
}
