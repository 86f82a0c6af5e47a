// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pairwise fine registration: point-to-plane ICP (Chen & Medioni 1991) with a robust
// kernel. Each iteration pairs every source point with its nearest target point (a k-d
// tree over the target), linearises the point-to-plane residuals n . (T p - q) in the
// six parameters of a small motion, solves the weighted normal equations and composes the
// update on the left. Robust weights (Tukey's biweight by default) let overlap borders and
// outliers pull less than the surface they share.

#include <string>

#include "common/filters/edge_points.h"
#include "common/geometry/geometry.h"
#include "common/geometry/knn.h"
#include "common/geometry/transform.h"

namespace sherd {

enum class RobustKernel { kL2, kHuber, kTukey };

struct IcpOptions {
  int max_iterations = 40;
  double max_correspondence_mm = 2.0;  // pairs farther apart take no part
  RobustKernel kernel = RobustKernel::kTukey;
  double kernel_scale_mm = 0.3;  // Huber's threshold, Tukey's cut-off, on the point-to-plane residual
  // Stop when an update moves less than this (rotation in radians times 100 mm, plus translation).
  double convergence_mm = 1e-4;
  // When the source has normals too, pairs whose normals differ by more than this take no
  // part: where two views' overlap ends, the unmatched rim of one pairs with the edge of
  // the other and, on a near surface of revolution, would turn it about the axis.
  double max_normal_angle_deg = 45;
  // A soft prior on how far the result may move from the initial pose, about the
  // target's centroid (0 = none). A near surface of revolution pins the turn about its
  // axis only by its details; with wide correspondences, the rims of a partial overlap
  // can turn it by a whole flute. The prior, weighed against the data as if each pair's
  // residual had the kernel scale as its sigma, keeps that turn within reason.
  double prior_rotation_sigma_deg = 0;
  double prior_translation_sigma_mm = 0;
  // Coarse to fine: a source of at least `coarse_min_points` is first aligned on every
  // `coarse_stride`-th point along its Z-order curve (an even spread over its surface)
  // until an update moves less than ten times convergence_mm (at most max_iterations, each
  // a `coarse_stride`-th of the cost), and then on every point (at most max_iterations).
  // Far from the pose a sparse subset steers as well as the whole; the end is the
  // every-point optimum, to within convergence_mm. 1 = off.
  int coarse_stride = 4;
  long coarse_min_points = 32768;
  void Check() const;
};

struct IcpResult {
  Rigid3d target_from_source = Rigid3d::Identity();
  int iterations = 0;         // on every point
  int coarse_iterations = 0;  // on the coarse subset first (IcpOptions::coarse_stride)
  bool converged = false;
  long correspondences = 0;  // within max_correspondence_mm, at the final pose
  double fitness = 0;        // correspondences / source points
  double rmse_mm = 0;        // point-to-point RMS over the correspondences, at the final pose
  // Failure is an outcome, not an exception: at some iteration fewer than 6 pairs lay
  // within reach (the start too far off, or nothing in common). The pose is then the last
  // one reached, and `failure` says why; no caller should use it.
  bool too_few_pairs = false;
  std::string failure;
  bool ok() const { return !too_few_pairs; }
};

// The target's normals are required (from the scanner, or EstimateNormals). `target_index`
// must index target.positions.
// `skip_target`, if given, tells the target points no pair may end on (a view's rim: see
// common/filters/edge_points.h BoundaryTest).
IcpResult AlignPointToPlane(const PointCloud& source, const PointCloud& target, const KnnIndex& target_index,
                            const Rigid3d& target_from_source_init, const IcpOptions& options = {},
                            const BoundaryTest* skip_target = nullptr);

// Paper 000 §3.5's speed-up: ICP of the source's edge points alone (EdgePointsOtsu,
// eqs. 12-21), then at most `refine_iterations` on the whole source. The source index is
// for the edge points' neighbourhoods.
struct EdgeIcpReport {
  long edge_points = 0;
  double threshold_mm = 0;
  IcpResult edges;  // the first stage
};
IcpResult AlignEdgePointsFirst(const PointCloud& source, const KnnIndex& source_index, const PointCloud& target,
                               const KnnIndex& target_index, const Rigid3d& target_from_source_init,
                               const IcpOptions& options = {}, int refine_iterations = 5,
                               EdgeIcpReport* report = nullptr);

// The point-to-plane normal equations J^T W J at a pose (rotation first, then translation,
// for a left-multiplied small motion of target_from_source): how firmly the overlap pins
// each direction of motion. A pose graph takes it as the edge's information.
Eigen::Matrix<double, 6, 6> IcpInformation(const PointCloud& source, const PointCloud& target, const KnnIndex& target_index,
                                           const Rigid3d& target_from_source, double max_correspondence_mm,
                                           const IcpOptions& options = {},
                                           const BoundaryTest* skip_target = nullptr);

// Unit normals from the principal axes of each point's k nearest neighbours, turned to
// face `viewpoint` (the sign matters for fusion, not for point-to-plane ICP).
void EstimateNormals(PointCloud* cloud, int k = 16, const Eigen::Vector3f& viewpoint = Eigen::Vector3f::Zero());
// The same with an index over cloud->positions the caller already has.
void EstimateNormals(PointCloud* cloud, const KnnIndex& index, int k = 16,
                     const Eigen::Vector3f& viewpoint = Eigen::Vector3f::Zero());

}  // namespace sherd
