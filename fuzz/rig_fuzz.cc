// SPDX-License-Identifier: GPL-3.0-or-later
// A rig configuration file (`--rig FILE.toml`).
#include "device/rig_config.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sherd::fuzz::Expect([&] { sherd::ParseRigToml(sherd::fuzz::Text(data, size), "fuzz.toml"); });
  return 0;
}
