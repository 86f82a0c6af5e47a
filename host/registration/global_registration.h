// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Global registration, with no prior pose: two clouds of one object (two sessions: the
// object upright, then flipped) sampled coarsely, described by Fast Point Feature
// Histograms (Rusu et al., ICRA 2009), matched as mutual nearest neighbours in feature
// space, and a rigid motion found by RANSAC over those matches with a cheap edge-length
// test on every sample before it is scored. ICP refines the result afterwards.

#include <memory>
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
  // Motions to report: the best consensus and up to hypotheses - 1 distinct runners-up
  // (a near-symmetric object has several motions that fit about as well; which one is
  // right only the other scans can tell). With more than one, RANSAC runs at least
  // min_iterations, so the runners-up are sampled as well as the best.
  int hypotheses = 1;
  int min_iterations = 20000;
  void Check() const;
};

struct GlobalResult {
  Rigid3d target_from_source = Rigid3d::Identity();
  long source_points = 0, target_points = 0;  // after sampling
  long matches = 0, inliers = 0;
  int iterations = 0;
  double fitness = 0;  // sampled source points within inlier_mm of the target
  std::vector<Rigid3d> alternatives;  // the runners-up, best first (options.hypotheses - 1 at most)
  // An outcome, not an exception: no motion is supported by at least 3 matches (nothing
  // in common); `failure` says so, and the motion is not to be used.
  bool found = true;
  std::string failure;
};

// A cloud sampled at options.voxel_mm and described by FPFH once, to be matched against
// many others (n scans make n (n - 1) / 2 pairs, but only n descriptions). It indexes its
// own sample, so it is neither copied nor moved.
class GlobalFeatures {
 public:
  // Throws InputError for a cloud without normals or too few points after sampling.
  GlobalFeatures(const PointCloud& cloud, const GlobalOptions& options);
  ~GlobalFeatures();
  GlobalFeatures(const GlobalFeatures&) = delete;
  GlobalFeatures& operator=(const GlobalFeatures&) = delete;
  const PointCloud& sample() const { return sample_; }
  const std::vector<Fpfh>& features() const { return features_; }
  const KnnIndex& index() const { return *index_; }
  double voxel_mm() const { return voxel_mm_; }

 private:
  PointCloud sample_;
  std::unique_ptr<KnnIndex> index_;
  std::vector<Fpfh> features_;
  double voxel_mm_;
};

// Throws InputError for bad input (no normals, too few points, bad options).
GlobalResult AlignGlobal(const PointCloud& source, const PointCloud& target, const GlobalOptions& options = {});
// The same for clouds described beforehand with the same options' voxel and radius.
GlobalResult AlignGlobal(const GlobalFeatures& source, const GlobalFeatures& target, const GlobalOptions& options = {});

}  // namespace sherd
