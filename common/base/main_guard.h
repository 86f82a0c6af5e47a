// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The exit-status contract of every command (docs/formats.md): 0 success, 1 the work failed,
// 2 bad usage or bad input, with the reason on stderr prefixed by the program's name.

#include <cstdio>
#include <exception>

#include "common/base/error.h"
#include "common/base/memory.h"

namespace sherd {

template <typename Run>
int GuardedMain(const char* program, Run&& run) {
  KeepLargeBlocks();
  try {
    return run();
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 1;
  }
}

}  // namespace sherd
