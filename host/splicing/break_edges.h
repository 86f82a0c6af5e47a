// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Break edges: the lines where a fracture face meets the intact wall. Across a true break
// the wall carries on, so at a point of one fragment's edge and the matching point of the
// other's, the walls' normals agree and the two edge lines run the same way. The wall's
// normal and the line's direction fix a rotation, the point the rest: one pair of edge
// points proposes a whole pose. Every pair votes for its pose in coarse bins; the fullest
// bins' mean poses are then counted edge point by edge point.
//
// This complements the point pair features on the fracture faces (host/ppf.h): on a thin
// wall the face is a strip a few samples wide whose point pairs look much like those of a
// wall lying on a wall, while its two edges are long lines, each with a wall that must
// carry on -- the break contours of paper 001, on a thick wall.

#include <cstdint>
#include <memory>
#include <vector>

#include "common/geometry/knn.h"
#include "common/geometry/transform.h"
#include "host/splicing/fragment_analysis.h"

namespace sherd {

struct BreakEdgeOptions {
  // In units of the analysis spacing.
  double key_spacing = 2.0;  // one edge point per cell of this size
  // The wall and the face beside an edge point: their sample points in a ring around it.
  // Normals nearer the line blend wall and face (they are fitted over a few spacings).
  double side_inner = 2, side_outer = 4;
  double tangent_radius = 4;           // the line's direction: the principal axis of its points within this
  double min_dihedral_deg = 25;        // where the face turns less from the wall, no edge
  double dihedral_tolerance_deg = 15;  // a pair's two edges: angles between wall and face agree
  double vote_rotation_deg = 20, vote_translation = 6;  // pose bins: rotation vector, and where A's centre goes
  int tries = 60;                    // the fullest bins, whose poses are refined and counted point by point
  int refine_rounds = 3;             // rounds of fitting a bin's pose to the edge points it pairs
  double reach = 1.5;                // an edge point lies on the other's edge within this ...
  double normal_tolerance_deg = 25;  // ... with walls agreeing and faces opposed within this
  int poses = 6;                     // distinct poses returned, most support first
  void Check() const;
};

struct BreakEdges {
  // Held by pointer, as the index is over its positions: they must not move when this does.
  std::unique_ptr<PointCloud> cloud = std::make_unique<PointCloud>();  // normals: the fracture face's
  std::vector<Eigen::Vector3f> wall;                                   // the intact wall's normal beside each point
  std::vector<Eigen::Vector3f> tangent;  // the line's direction, wall x tangent into the face
  std::unique_ptr<KnnIndex> index;
  const PointCloud& points() const { return *cloud; }
  std::size_t size() const { return cloud->size(); }
};

// `sample_index` is over f.sample.
BreakEdges FindBreakEdges(const AnalysedFragment& f, const KnnIndex& sample_index, const BreakEdgeOptions& options);

// A's edge points that `b_from_a` lays on B's edge.
long EdgeSupport(const BreakEdges& a, const BreakEdges& b, const Rigid3d& b_from_a, double spacing_mm,
                 const BreakEdgeOptions& options);

struct EdgePose {
  Rigid3d b_from_a = Rigid3d::Identity();
  long support = 0;
};

// Poses of A against B, most support first; `spacing_mm` scales the options.
std::vector<EdgePose> MatchBreakEdges(const BreakEdges& a, const BreakEdges& b, double spacing_mm,
                                      const BreakEdgeOptions& options);

}  // namespace sherd
