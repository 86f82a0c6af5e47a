// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// How a program's heap keeps the large blocks it frees.

namespace sherd {

// Images and traces of a few megabytes each are allocated and freed again for every view and
// every frame. By default glibc maps each such block afresh and hands it back on free, so
// every use faults its pages in again; kept in the heap (blocks up to 32 MB, glibc's largest
// setting, and the heap's top never trimmed) they are reused. A virtual calibration took 30 %
// less time so, a tenth of it in the kernel before. Called first thing by the programs'
// mains (common/base/main_guard.h) and the test programs; does nothing but on glibc.
void KeepLargeBlocks();

}  // namespace sherd
