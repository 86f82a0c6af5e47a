// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pose-graph optimisation over SE(3): nodes are poses world_from_node, edges are measured
// relative poses i_from_j with a 6x6 information matrix. Gauss-Newton on the residual
//   e_ij = Log(X_i^-1 X_j Z_ij^-1)  (the left error in frame i)
// which is exactly the small motion the point-to-plane ICP solves for, so the ICP's
// normal equations at convergence are the edge's information as they stand.
// Log/Exp: LogRigid/ExpRigid (common/transform.h), as ICP's updates.

#include <Eigen/Core>
#include <vector>

#include "common/geometry/transform.h"

namespace sherd {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct PoseGraphEdge {
  int i = 0, j = 0;
  Rigid3d i_from_j = Rigid3d::Identity();
  Matrix6d information = Matrix6d::Identity();  // order: rotation (rad), translation (mm)
};

struct PoseGraphOptions {
  int max_iterations = 30;
  double convergence = 1e-9;  // stop when the step's norm (rad and mm) is below this
  int fixed_node = 0;         // the gauge: this node keeps its pose
  void Check() const;
};

struct PoseGraphReport {
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;  // sum of e^T I e
};

// Refines world_from_node in place. Throws InputError for edges naming absent nodes.
PoseGraphReport OptimisePoseGraph(std::vector<Rigid3d>* world_from_node, const std::vector<PoseGraphEdge>& edges,
                                  const PoseGraphOptions& options = {});

}  // namespace sherd
