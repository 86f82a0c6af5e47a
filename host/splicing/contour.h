// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Break contours of thin shards (paper 001, §3.2-3.3). A glass or thin ceramic shard's
// break is a strip a few samples wide between its two skins; its contour is the strip's
// mid-line, a closed 3D curve round the shard (or open where the shard keeps a piece of
// the rim). The strip's points are pulled onto its mid-line (mean shift across it), linked
// by a minimum spanning tree whose longest path is the curve, and the curve is smoothed
// and resampled evenly. Along it: the curvature of eq. 3.1, the cusps where it turns
// sharply (where three shards met), the skins' common axis, the direction into the shard
// and the wall's thickness -- what the skins say about the contour, beyond the paper.

#include <Eigen/Core>
#include <vector>

#include "host/splicing/fragment_analysis.h"

namespace sherd {

struct ContourOptions {
  // In units of the analysis spacing.
  double contraction_radius = 3;  // each strip point moves to the mean of its neighbours within this
  int contraction_passes = 3;
  double link = 4;                // pulled points this close are linked (bridging gaps in the labels)
  double smoothing = 2;           // Gaussian sigma along the curve, in steps
  double min_length = 24;         // shorter curves are dropped
  double side_radius = 5;         // the skins beside a contour point: intact points within this
  // Eq. 3.1 at a scale: derivatives by central differences over cusp_window steps. A cusp is
  // a local maximum of the curvature at which the curve turns by more than cusp_turn_deg
  // over the window either side (kappa x 2 x window): a smooth break meanders by less, a
  // corner where three shards met turns by more, and the noise of a contour a spacing
  // apart gives curvatures of about 1 / (window x spacing) -- under the cut.
  int cusp_window = 4;
  double cusp_turn_deg = 40;
  // A rim's lip is an edge of the shell too, but rounded: across it the input's normals
  // sweep evenly from one skin's to the other's, where a break's sit at the skins' and the
  // face's with few between. A contour point is on a lip when, of the input's normals
  // within a wall's thickness that are neither skin's (more than 25 degrees off the axis
  // either way), more than lip_share lie between 25 and 65 degrees off it (either way):
  // an even sweep puts 0.62 there, a flat face a few.
  double lip_share = 0.45;
  void Check() const;
};

struct BreakContour {
  std::vector<Eigen::Vector3d> points;  // evenly `step` apart, in the fragment's file frame
  std::vector<Eigen::Vector3d> axis;    // the skins' normal axis there (sign arbitrary)
  std::vector<Eigen::Vector3d> inward;  // unit, across the contour into the shard, within the wall
  std::vector<double> thickness;        // the wall's, between the skins (0 where unseen)
  std::vector<double> curvature;        // eq. 3.1, 1 / unit
  std::vector<int> cusps;               // indices into points
  bool closed = false;
  double step = 0;
  std::size_t size() const { return points.size(); }
};

// Eq. 3.3: the geodesic length of a polyline, the sum of its chords (and, closed, the
// chord back to the start).
double GeodesicLength(const std::vector<Eigen::Vector3d>& points, bool closed);

// Eq. 3.1, kappa = |r' x r''| / |r'|^3, with derivatives over `window` steps either side
// (wrapping round a closed curve; an open one's ends take the nearest interior value).
std::vector<double> Curvature(const std::vector<Eigen::Vector3d>& points, bool closed, int window);

// Indices of the cusps: local maxima of `curvature` within `window` steps at which the
// curve turns by more than `turn_deg` over 2 x window steps of `step`.
std::vector<int> FindCusps(const std::vector<double>& curvature, bool closed, int window, double step,
                           double turn_deg);

// A polyline resampled at `step` along its length (closed: round the loop).
std::vector<Eigen::Vector3d> ResampleCurve(const std::vector<Eigen::Vector3d>& points, bool closed, double step);

// The break contours of an analysed fragment, longest first; none when its fracture points
// do not make a strip (a solid's broad faces give curves too, but no strip mid-line: the
// caller decides by the wall's thickness, ContourThickness). Lips are cut out of them
// (where the input has normals) and, if `lips` is given, their points go there.
std::vector<BreakContour> ExtractContours(const AnalysedFragment& fragment, const ContourOptions& options = {},
                                          std::vector<Eigen::Vector3d>* lips = nullptr);

// The median wall thickness along a fragment's contours (0 for none).
double ContourThickness(const std::vector<BreakContour>& contours);

}  // namespace sherd
