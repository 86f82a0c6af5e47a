// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Feature lines of a scanned surface (paper 000, §4.2-4.3: line drawings from the principal
// curvatures, flat regions left blank): ridges and valleys -- the creases a draughtsman draws
// -- found as the extrema of a principal curvature across the line, after Ohtake et al.
// (SIGGRAPH 2004), on points rather than a mesh.
//
// How: at each point a quadric fitted over `radius` spacings gives the principal curvatures
// and directions (the second fundamental form's eigen-pairs). A point's ridge strength is
// how much its larger curvature exceeds the median of its surroundings (so the turn of the
// vessel itself, the neck's tight one as much as the belly's, is no feature), its valley
// strength the same of the smaller curvature, negated. A point is on a line where its
// strength is a maximum across the line (along the curvature's own direction: Canny's
// non-maximum suppression), above a threshold (a turn of `min_turn_deg` over the fit's
// radius, or three times the noise the flat parts show, whichever is more), grown from
// points twice as strong (hysteresis). The points are linked into polylines by a spanning
// tree whose longest paths are peeled off in turn.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/knn.h"

namespace sherd {

struct Curvatures {
  std::vector<float> kmax, kmin;                // 1/mm, kmax >= kmin, positive convex outward
  std::vector<Eigen::Vector3f> dmax, dmin;      // unit principal directions, in the tangent plane
  std::vector<float> residual;                  // RMS of the fit, mm
  std::size_t size() const { return kmax.size(); }
};

// Quadric fits over each point's neighbours within `radius_mm` that face the same way
// (the sample must have outward unit normals).
Curvatures PrincipalCurvatures(const PointCloud& sample, const KnnIndex& index, double radius_mm);

enum class LineKind : std::uint8_t { kRidge, kValley, kBreak };
const char* ToString(LineKind kind);

struct FeatureLine {
  LineKind kind = LineKind::kRidge;
  std::vector<Eigen::Vector3f> points;  // in the sample's frame, about a spacing apart
  double strength = 0;                  // median strength (1/mm), 0 for breaks
  double Length() const;
};

struct FeatureLineOptions {
  // In units of the sample's spacing.
  double radius = 3;          // the quadric fits'
  double context = 8;         // the surroundings whose median curvature is the base
  double link = 2.5;          // line points this close are joined
  double min_length = 14;     // shorter lines are dropped (a scan's noise leaves short ones)
  double min_turn_deg = 6;    // the weakest crease drawn: this turn over the fit's radius
  double noise_factor = 3;    // or this many times the strength the surface's noise gives
  bool ridges = true, valleys = true;
  void Check() const;
};

struct FeatureLineResult {
  std::vector<FeatureLine> lines;
  Curvatures curvatures;
  std::vector<float> ridge_strength, valley_strength;  // per sample point, 1/mm
  double threshold = 0;                                // the strength cut used, 1/mm
};

// Ridges and valleys of an evenly spaced sample with outward unit normals.
FeatureLineResult FindFeatureLines(const PointCloud& sample, double spacing_mm, const FeatureLineOptions& options = {});

// Polylines through flagged points of a sample: points closer than `link_mm` are joined,
// each connected set's minimum spanning tree gives its longest path, then the longest of
// what is left, until the paths are shorter than `min_length_mm`.
std::vector<std::vector<Eigen::Vector3f>> LinkPoints(const std::vector<Eigen::Vector3f>& points, double link_mm,
                                                     double min_length_mm);

}  // namespace sherd
