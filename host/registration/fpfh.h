// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Fast Point Feature Histograms (Rusu, Blodow and Beetz, ICRA 2009): 3 x 11 bins of the
// Darboux-frame angles between a point and its neighbours, each point's own histogram
// plus its neighbours' weighted by inverse distance.

#include <array>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/knn.h"

namespace sherd {

using Fpfh = std::array<float, 33>;

// One FPFH per point of `cloud` (which needs normals), from the neighbours within
// `radius_mm` (`index` over cloud.positions).
std::vector<Fpfh> ComputeFpfh(const PointCloud& cloud, const KnnIndex& index, double radius_mm);

}  // namespace sherd
