// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Matching break contours (paper 001, §3.3-3.7). Each contour is cut into segments of
// l_min steps (eq. 3.2), the cut started again every T steps from an anchor (§3.3.1).
// Each segment is embedded in 2D by local tangent space alignment (LTSA, Zhang & Zha
// 2004; §3.4.1); the polygons two segments' embeddings draw are compared by their
// intersection over union (eq. 3.4), and pairs above the tolerance tau are possible
// matches. The paper then lengthens each possible match five points at a time at one end,
// then at the other, while the IoU grows (§3.5); the matched points give the pose
// (Kabsch), refined by ICP of the two contours (§3.7).
//
// Beyond the paper, a pose is judged by what the contours do once it is applied: the
// length of A's contour that then lies along B's with the shards on opposite sides of it
// and their walls' axes agreeing (an overlap that the length search only estimates), and
// the skins' thickness agreeing along it.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "common/geometry/transform.h"
#include "host/splicing/contour.h"

namespace sherd {

enum class ContourScore { kOverlap, kIoU };  // beyond the paper; the paper's (eq. 3.4)
// Which segment pairs are taken further: the paper's, by IoU above tau; or, beyond it, by
// the contours' signed bulge profiles. At every point and at three scales, the point's
// offset from the chord between its neighbours k steps either way, along the direction
// into the shard and along the wall's axis (the frame the contour's tangent and the
// inward direction make), over k steps. Across a true break the shards lie on opposite
// sides, so one side's bulge into its shard is the other's away from it: the profiles
// agree with the inward component turned over, and B's segments are tried at every start
// both ways round. The IoU of LTSA embeddings hardly tells segments apart (any two
// smooth arcs embed alike); the profiles keep the side and the bend.
enum class ContourRetrieval { kProfile, kIoU };

struct ContourMatchOptions {
  int segment = 40;          // l_min, in contour steps (eq. 3.2)
  int anchor_shift = 4;      // T, in steps (§3.3.1)
  int ltsa_neighbours = 8;   // k of LTSA's local neighbourhoods
  double tau = 0.5;          // IoU tolerance: possible matches score above it
  int candidates = 48;       // segment pairs per shard pair taken further, best first
  int extend = 5;            // §3.5: points added at an end per step of the length search
  int max_segment = 200;     // the length search stops here
  bool length_search = false;  // §3.5 (the overlap measures the matched length itself)
  double reach = 1.5;        // in steps: a contour point lies on the other's within this
  double axis_deg = 30;      // walls' axes agree within this
  int icp_iterations = 20;
  ContourScore score = ContourScore::kOverlap;
  ContourRetrieval retrieval = ContourRetrieval::kProfile;
  void Check() const;
};

// LTSA: an m x d embedding of the points (their order is the curve's), each coordinate
// scaled to unit mean square; neighbourhoods of k consecutive points.
Eigen::MatrixXd Ltsa(const std::vector<Eigen::Vector3d>& points, int d, int k);

// A polygon rasterised on a 64 x 64 grid over [-2.5, 2.5]^2, one bit per cell.
using Raster = std::array<std::uint64_t, 64>;
Raster RasterisePolygon(const Eigen::MatrixXd& polygon);  // m x 2, closed by its last edge
double RasterIoU(const Raster& a, const Raster& b);

// LTSA recovers coordinates only up to an affine map, and for a curve embedded in the
// plane its second coordinate is nearly degenerate with the first's square (both are
// locally affine in the neighbourhoods' coordinates), so two embeddings of one curve can
// differ by any turn within that plane. `from` turned (or reflected) onto `to` by
// orthogonal Procrustes, point i onto point i.
Eigen::MatrixXd AlignEmbedding(const Eigen::MatrixXd& from, const Eigen::MatrixXd& to);

// Eq. 3.4 between two embedded segments of as many points, B aligned onto A
// (AlignEmbedding) traversed either way: the larger IoU, and whether B runs against A.
struct SegmentIoU {
  double iou = 0;
  bool reversed = false;
};
SegmentIoU CompareEmbeddings(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

struct ContourPairMatch {
  double iou = 0;          // the paper's score, of the segments that gave the pose
  // A's contour along B's at the pose, in the data's units, each point weighed by
  // 1 - (d / reach)^2: a true break closes to within the contours' noise.
  double overlap = 0;
  double rms = 0;          // of those points' distances
  double thickness_ratio = 0;  // the walls' median thicknesses along the overlap, smaller over larger
  double score = 0;        // as ContourMatchOptions::score says
  Rigid3d b_from_a = Rigid3d::Identity();
  int segment_points = 0;  // after the length search
};

// The best distinct poses of A's contours against B's, best score first (none when
// nothing scores above tau).
std::vector<ContourPairMatch> MatchContours(const std::vector<BreakContour>& a, const std::vector<BreakContour>& b,
                                            const ContourMatchOptions& options = {}, int poses = 4);

// The overlap of A's contours along B's at a given pose, refined by the contours' ICP or
// not: what MatchContours measures of each of its poses.
ContourPairMatch MeasureContours(const std::vector<BreakContour>& a, const std::vector<BreakContour>& b,
                                 const Rigid3d& b_from_a, const ContourMatchOptions& options = {}, bool refine = false);

// §3.6: Kruskal's minimum spanning tree (a forest where the graph falls apart) over the
// edges' non-matching weights 1 - score, edges scoring tau or less left out. Returns the
// edges taken, as indices into `edges`.
struct ScoredEdge {
  int a = 0, b = 0;
  double score = 0;
};
std::vector<int> MinimumSpanningTree(int nodes, const std::vector<ScoredEdge>& edges, double tau);

}  // namespace sherd
