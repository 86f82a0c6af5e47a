// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Edge (contour) points of a scanned surface, from how far each point sits from the
// centroid of its k nearest neighbours: inside a sampled surface the neighbours surround
// the point and their centroid is close; on the rim of a view, at a crease or a hole they
// lie to one side.
//
// EdgePointsOtsu is paper 000's §3.5 (eqs. 12-21): z compressed to 256 grey levels H,
// the H-weighted centroid of the k = 16 neighbours (eq. 20), the distance to it (eq. 21),
// and the edge class by Otsu's threshold (eqs. 12-19) on the distances' histogram (the
// paper thresholds D with t; we take the histogram of D, quantised to 256 levels, as the
// "image" Otsu splits). The ICP speed-up registers these points alone first.
//
// BoundaryTest is the scale-free test the registration uses to keep pairs off a view's
// rim: the centroid's offset over the neighbourhood's radius (a half disc puts it at
// 4/(3 pi) = 0.42 of the radius, a full one near 0).

#include <atomic>
#include <cstdint>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/knn.h"

namespace sherd {

struct EdgePointsReport {
  double threshold_mm = 0;  // Otsu's t, back in millimetres
  long edge_points = 0;
};

// Indices of the edge points. `index` must index cloud.positions.
std::vector<std::uint32_t> EdgePointsOtsu(const PointCloud& cloud, const KnnIndex& index, int k = 16,
                                          EdgePointsReport* report = nullptr);

// Whether a point is on the boundary: its neighbours' centroid is more than `ratio` of the
// neighbourhood's radius away. Each point's answer is computed when first asked for and
// kept: ICP asks only about the points its pairs end on, a small part of a dense view, so
// most are never computed. Safe to ask from many threads: two asking at once compute the same answer.
// The cloud and the index must outlive it.
class BoundaryTest {
 public:
  BoundaryTest(const PointCloud& cloud, const KnnIndex& index, int k = 16, double ratio = 0.25);
  bool operator()(std::uint32_t i) const;
  std::size_t size() const { return state_.size(); }

 private:
  const PointCloud* cloud_;
  const KnnIndex* index_;
  int k_;
  double ratio_;
  mutable std::vector<std::atomic<std::uint8_t>> state_;  // 0: not asked yet, 1: inside, 2: boundary
};

}  // namespace sherd
