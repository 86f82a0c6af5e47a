// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The backends this build has, named in one place (builtin_backends.cc). Which of the real
// ones are built is a build option each (SHERD_WITH_LIBCAMERA, _GPIO, _KMS, _DLPC350); the
// virtual rig and V4L2 need no library and are always there.
#include <string>
#include <vector>

namespace sherd {

struct BuiltinBackend {
  const char* name;     // as a rig file names it
  const char* option;   // the build option that brings it, or "" when always built
  bool built;
  void (*register_backends)();  // adds its factories (null when not built)
  std::string (*describe)();    // the hardware it finds here (null: nothing to find)
};

const std::vector<BuiltinBackend>& BuiltinBackends();

// Registers every built backend's factories, once.
void RegisterBuiltinBackends();

// What real hardware this machine has, backend by backend, for `sherd-scan devices`;
// a backend left out of the build says so and names its option.
std::string DescribeHardware();

}  // namespace sherd
