// SPDX-License-Identifier: GPL-3.0-or-later
// calibration.json (sherd-calibration/1), as `--calibration FILE` and a session give it.
#include "common/sl/calibration.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sherd::fuzz::Expect([&] { sherd::ParseCalibration(sherd::fuzz::Text(data, size), "fuzz.json"); });
  return 0;
}
