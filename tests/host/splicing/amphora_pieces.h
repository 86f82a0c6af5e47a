// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The built-in amphora (a 5 mm wall) broken in four, on a coarser grid than the default so
// that the tests that need real breaks make them quickly; in the original's frame.
#include <vector>

#include "common/sim/builtin_objects.h"
#include "host/synthetic/fracture.h"

namespace sherd::testing {

inline std::vector<Fragment> AmphoraInFourPieces() {
  FractureOptions o;
  o.pieces = 4;
  o.voxel_mm = 0.6;
  return FractureMesh(MakeAmphora(), o);
}

}  // namespace sherd::testing
