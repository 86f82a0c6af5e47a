// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Multiway registration of scans from any scanner, each in its own frame, in any order,
// with no prior (after Choi, Zhou and Koltun, CVPR 2015, as Open3D's multiway pipeline):
//  1. every pair is registered globally (FPFH + RANSAC, global_registration.h) and refined
//     by coarse-to-fine point-to-plane ICP; a pair that overlaps enough is a candidate edge;
//     A pair may keep several distinct motions that fit (a near-symmetric object, such as
//     a fluted vessel seen without its handles, fits turned by a flute as well as it fits
//     right): which one is right only the other scans can tell.
//  2. the scans are placed one by one, each by the motion that agrees with the most pairs
//     to the scans already placed, starting from each of the motions that overlap most;
//     the placement whose loops agree best wins (a wrong motion pairs well on its own but
//     breaks the loops it is in);
//  3. a pose graph over the kept edges, ICP of every overlapping pair from its poses, and
//     the graph again, so the loops' error is spread instead of piled on one scan.
// Scans that no edge joins to the largest group are reported with the reason, not forced in.
// All lengths follow the data: the scans' point spacing and size (ScanScale), so the same
// defaults serve a 20 mm figurine and a 2 m statue.

#include <optional>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/transform.h"
#include "host/registration/global_registration.h"
#include "host/registration/icp.h"
#include "host/registration/pose_graph.h"

namespace sherd {

// The scale of the data: the median of the scans' median point spacings and of their
// bounding-box diagonals.
struct ScanScale {
  double spacing_mm = 0, extent_mm = 0;
};
ScanScale MeasureScale(const std::vector<PointCloud>& scans);
ScanScale MeasureScale(const PointCloud& scan);

struct MultiwayOptions {
  // Global registration's cell; 0: max(3 spacings, extent / 70). Its feature radius is
  // 5 cells and its inlier distance 1.5 cells, as GlobalOptions' defaults.
  double voxel_mm = 0;
  double sample_mm = 0;         // ICP's source sample; 0: max(2 spacings, extent / 200)
  double kernel_scale_mm = 0;   // the last ICP stage's Tukey scale; 0: 1 spacing
  double min_overlap = 0.25;    // an edge pairs at least this share of one of its scans' samples
  int hypotheses = 4;           // distinct motions per pair from RANSAC, each refined by ICP
  // A fit's median point-to-plane distance may be at most this many times the scans' noise
  // (plus a tenth of their spacing): a similar shape fitted wrongly lies farther off.
  double noise_factor = 4;
  double loop_rotation_deg = 2; // a loop edge that disagrees with the tree more is dropped
  double loop_translation_voxels = 1;
  int refine_rounds = 2;        // ICP + pose graph from the poses found
  // Optional priors. model_from_scan per scan (empty, or one per scan): pairs are then
  // refined from them and registered globally only where that fails.
  std::vector<std::optional<Rigid3d>> prior;
  // Views taken in order around a turntable this many degrees apart (0: no such prior):
  // only neighbours up to two steps apart are paired, and a pair whose relative rotation
  // is not its steps' angle (within turntable_tolerance_deg) is dropped.
  double turntable_deg = 0;
  double turntable_tolerance_deg = 10;
  unsigned seed = 1;
  PoseGraphOptions graph;
  void Check() const;
};

struct MultiwayEdge {
  int i = 0, j = 0;
  Rigid3d i_from_j = Rigid3d::Identity();
  double overlap = 0;  // the larger of the two scans' shares that pair within reach
  double rmse_mm = 0;
  double plane_median_mm = 0;  // median point-to-plane distance of the pairs within reach
  long global_inliers = 0;  // 0 where the edge came from a prior or from refinement
  bool used = false;
  std::string dropped;  // why it is not used (empty if used)
};

struct MultiwayResult {
  ScanScale scale;
  GlobalOptions global;  // as used
  double sample_mm = 0, kernel_scale_mm = 0;
  int reference = -1;                 // the scan whose frame is the model's
  std::vector<Rigid3d> model_from_scan;
  std::vector<bool> placed;
  std::vector<std::string> why_not;   // per scan: why it was not placed (empty if placed)
  std::vector<MultiwayEdge> edges;    // every pair tried
  PoseGraphReport graph;
  int pairs_tried = 0;
  double seconds = 0;
};

// `scans` in millimetres, with normals. Throws InputError for fewer than two scans, scans
// without normals or bad options; a scan that fits nothing is an outcome (placed false).
MultiwayResult RegisterMultiway(const std::vector<PointCloud>& scans, const MultiwayOptions& options = {});

}  // namespace sherd
