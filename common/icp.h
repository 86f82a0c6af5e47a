// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pairwise fine registration: point-to-plane ICP (Chen & Medioni 1991) with a robust
// kernel. Each iteration pairs every source point with its nearest target point (a k-d
// tree over the target), linearises the point-to-plane residuals n . (T p - q) in the
// six parameters of a small motion, solves the weighted normal equations and composes the
// update on the left. Robust weights (Tukey's biweight by default) let overlap borders and
// outliers pull less than the surface they share.

#include "common/geometry.h"
#include "common/knn.h"
#include "common/transform.h"

namespace sherd {

enum class RobustKernel { kL2, kHuber, kTukey };

struct IcpOptions {
  int max_iterations = 40;
  double max_correspondence_mm = 2.0;  // pairs farther apart take no part
  RobustKernel kernel = RobustKernel::kTukey;
  double kernel_scale_mm = 0.3;  // Huber's threshold, Tukey's cut-off, on the point-to-plane residual
  // Stop when an update moves less than this (rotation in radians times 100 mm, plus translation).
  double convergence_mm = 1e-4;
  void Check() const;
};

struct IcpResult {
  Rigid3d target_from_source = Rigid3d::Identity();
  int iterations = 0;
  bool converged = false;
  long correspondences = 0;  // within max_correspondence_mm, at the final pose
  double fitness = 0;        // correspondences / source points
  double rmse_mm = 0;        // point-to-point RMS over the correspondences, at the final pose
};

// The target's normals are required (from the scanner, or EstimateNormals). `target_index`
// must index target.positions.
IcpResult AlignPointToPlane(const PointCloud& source, const PointCloud& target, const KnnIndex& target_index,
                            const Rigid3d& target_from_source_init, const IcpOptions& options = {});

// Unit normals from the principal axes of each point's k nearest neighbours, turned to
// face `viewpoint` (the sign matters for fusion, not for point-to-plane ICP).
void EstimateNormals(PointCloud* cloud, int k = 16, const Eigen::Vector3f& viewpoint = Eigen::Vector3f::Zero());
// The same with an index over cloud->positions the caller already has.
void EstimateNormals(PointCloud* cloud, const KnnIndex& index, int k = 16,
                     const Eigen::Vector3f& viewpoint = Eigen::Vector3f::Zero());

}  // namespace sherd
