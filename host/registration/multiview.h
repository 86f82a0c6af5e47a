// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Multi-view registration of a turntable scan: each view is registered to its next
// neighbours around the turn (the last ones close the loop back to the first) by
// coarse-to-fine point-to-plane ICP from the rig's prior, and a pose graph spreads what
// is left of the loop's error over every view instead of piling it on the last one.

#include <vector>

#include "host/registration/icp.h"
#include "host/registration/pose_graph.h"

namespace sherd {

struct MultiviewOptions {
  int neighbours = 2;        // edges from each view to the next k views (mod n)
  double sample_mm = 1.0;    // ICP moves one source point per cell of this size
  // Correspondence distance per ICP stage, coarse to fine; each stage's kernel scale is a
  // third of it, the last stage's is icp.kernel_scale_mm. Where the first stage moves a
  // view, the others run again from the prior without it, and the closer fit is kept.
  std::vector<double> schedule_mm = {12, 5, 2};
  // How far the prior may be off (the ICP's soft prior, common/icp.h), per view pair.
  double prior_rotation_sigma_deg = 5;
  double prior_translation_sigma_mm = 10;
  double min_fitness = 0.1;  // an edge whose views overlap less than this is dropped
  IcpOptions icp;            // the last stage; icp.max_correspondence_mm is ignored
  PoseGraphOptions graph;
  void Check() const;
};

struct MultiviewEdge {
  int i = 0, j = 0;
  Rigid3d i_from_j = Rigid3d::Identity();
  double fitness = 0, rmse_mm = 0;
  int iterations = 0;
  bool used = false;  // kept for the pose graph
};

struct MultiviewResult {
  std::vector<Rigid3d> object_from_camera;
  std::vector<MultiviewEdge> edges;
  PoseGraphReport graph;
};

// Keeps one point per cell of side `cell_mm` (the one nearest the cell's centre), with its attributes.
// `views` in their camera frames, with normals (EstimateNormals otherwise);
// object_from_camera_init the prior. View 0 keeps its prior (the gauge).
MultiviewResult RegisterViews(const std::vector<PointCloud>& views, const std::vector<Rigid3d>& object_from_camera_init,
                              const MultiviewOptions& options = {});

}  // namespace sherd
