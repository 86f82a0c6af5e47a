// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Fusion of registered views into one cloud: the points of all views are binned in
// cubic cells and each cell's points become one point, their mean weighted by quality,
// so where views overlap the noise averages down instead of doubling. Points whose
// normals disagree (the two faces of a thin wall in one cell) are kept apart.

#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

struct FusionOptions {
  double cell_mm = 0.5;
  void Check() const;
};

struct FusionReport {
  long input_points = 0, output_points = 0;
};

// `views` already in one frame, with normals. Output: positions, normals, colours if
// every view has them, and quality = the summed weight of the points each one merges.
PointCloud FuseViews(const std::vector<PointCloud>& views, const FusionOptions& options = {},
                     FusionReport* report = nullptr);

}  // namespace sherd
