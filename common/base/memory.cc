// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/base/memory.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace sherd {

void KeepLargeBlocks() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace sherd
