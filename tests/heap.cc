// SPDX-License-Identifier: GPL-3.0-or-later
// Every test program keeps its heap's large blocks as the programs do (common/base/memory.h),
// before any case runs.
#include "common/base/memory.h"

namespace {

[[maybe_unused]] const bool kept = [] {
  sherd::KeepLargeBlocks();
  return true;
}();

}  // namespace
