// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Global registration, with no prior pose: two clouds of one object (two sessions: the
// object upright, then flipped) sampled coarsely, described by Fast Point Feature
// Histograms (Rusu et al., ICRA 2009), matched as mutual nearest neighbours in feature
// space, and a rigid motion found by RANSAC over those matches with a cheap edge-length
// test on every sample before it is scored. ICP refines the result afterwards.

#include <string>
#include <vector>

#include "common/geometry/geometry.h"
#include "host/registration/fpfh.h"
#include "common/geometry/transform.h"

namespace sherd {

struct GlobalOptions {
  double voxel_mm = 3.0;            // both clouds: one point per cell of this size
  double feature_radius_mm = 15.0;  // FPFH neighbourhood
  double inlier_mm = 4.5;           // a match agrees with a motion within this distance
  double edge_similarity = 0.9;     // a sample's edges must agree in length to this ratio
  int max_iterations = 200000;
  double confidence = 0.9999;
  unsigned seed = 1;
  void Check() const;
};

struct GlobalResult {
  Rigid3d target_from_source = Rigid3d::Identity();
  long source_points = 0, target_points = 0;  // after sampling
  long matches = 0, inliers = 0;
  int iterations = 0;
  double fitness = 0;  // sampled source points within inlier_mm of the target
  // An outcome, not an exception: no motion is supported by at least 3 matches (nothing
  // in common); `failure` says so, and the motion is not to be used.
  bool found = true;
  std::string failure;
};

// Throws InputError for bad input (no normals, too few points, bad options).
GlobalResult AlignGlobal(const PointCloud& source, const PointCloud& target, const GlobalOptions& options = {});

}  // namespace sherd
