// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Orthographic views of a sampled surface with hidden lines removed. A view is a frame
// (right, up, towards the viewer) chosen from the object's axes: its rotation axis when it
// is a body of revolution, else its principal axes (the longest up, a fragment's outer face
// towards the viewer). The surface is splatted into a depth map at half the spacing; the
// outline is the map's coverage traced (OpenCV's contours), occluding contours are where
// the depth jumps inside it, and a feature line is drawn where its points are not behind
// the surface.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"
#include "host/drawing/drawing.h"
#include "host/drawing/feature_lines.h"

namespace sherd {

struct ViewFrame {
  std::string name;                                      // front, side, top, back
  Eigen::Vector3d right = Eigen::Vector3d::UnitX(), up = Eigen::Vector3d::UnitZ(), towards = -Eigen::Vector3d::UnitY();
};

// Front, side (from the right) and top views. `up`: the object's axis when it has one (zero:
// none: the longest principal axis), either way turned to the file's +z; `outward`: the mean outward normal of its intact surface, which a fragment's front
// view faces (zero: none).
std::vector<ViewFrame> ChooseViews(const PointCloud& sample, const Eigen::Vector3d& up, const Eigen::Vector3d& outward);

struct ViewOptions {
  double splat = 1.0;       // splat radius, in spacings
  double hidden_tol = 2.0;  // a line point this far behind the surface (spacings) still shows
  double jump = 4.0;        // a depth step larger than this (spacings) is an occluding contour
  double stipple = 3.0;     // one dot of a break's surface per cell this wide (spacings)
  // Holes in the coverage narrower than this and contours shorter (spacings) are left out: a
  // scan's gaps between points and its stray points, not the object's shape.
  double min_size = 12.0;
};

// One view's panel: outline, contours, the visible parts of `lines`, the visible break
// surface (`fracture` flags sample points; empty: none) stippled.
Panel DrawView(const PointCloud& sample, double spacing, const std::vector<FeatureLine>& lines,
               const std::vector<std::uint8_t>& fracture, const ViewFrame& view, const ViewOptions& options = {});

}  // namespace sherd
