// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The profile of a wheel-made vessel or of one of its sherds: the archaeologist's standard
// drawing. A body of revolution's surface normals all meet its axis, so the axis is the line
// the normal lines meet best: first the linear line complex of pitch zero that holds them
// (Pottmann and Randrup 1998, "Rotational and helical surface approximation for reverse
// engineering": the smallest eigenvector of a 6x6 moment matrix of the normals' Pluecker
// coordinates), then Gauss-Newton on the lines' distances to the axis with Cauchy weights,
// which leave out what is not of revolution (handles, stamps, breaks). Each point then has
// a radius and a height; the outer and inner walls' radii, binned by height, are the
// profile; the wall's thickness is the distance between them, and the rim's diameter is the
// outer wall's, extrapolated to the lip's height. Uncertainties come from a bootstrap over
// the points.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

struct Axis {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();      // on the axis, nearest the points' centroid
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ(); // unit, towards the rim
};

struct AxisFit {
  Axis axis;
  bool ok = false;         // false: the points do not determine one axis (a plane, a sphere)
  std::string why;         // when not ok
  double rms_mm = 0;       // of the inliers' normal lines' distances to the axis
  double inlier_share = 0;
  std::vector<float> weight;  // per point, the final robust weight (0..1)
};

struct ProfileOptions {
  int iterations = 30;
  double bin_mm = 0;          // profile step along the axis; 0: twice the points' spacing, at least 0.5 mm
  int bootstrap = 16;         // resamplings for the uncertainties (0: none)
  double min_turn_deg = 5;    // the normals must turn this much about the axis to fix it
  void Check() const;
};

struct ProfilePoint {
  double z = 0, r = 0;  // height along the axis from the axis point, radius (mm)
  double spread = 0;    // of the radii at that height (robust sigma, mm): how round the wall is
};

struct VesselEnd {
  double z = 0;               // height of the end (the lip's top for a rim)
  double diameter_mm = 0;     // outer wall's, at that height
  double uncertainty_mm = 0;  // one sigma, from the bootstrap
  bool intact = false;        // the end is the vessel's own (a lip or a base), not a break
};

struct VesselProfile {
  AxisFit fit;
  double axis_uncertainty_deg = 0;       // one sigma of the direction, from the bootstrap
  std::vector<ProfilePoint> outer, inner;  // by increasing z
  std::vector<double> thickness;           // per outer point: to the inner wall, 0 where unseen
  VesselEnd top, bottom;                    // top: the end the axis points to
  std::optional<VesselEnd> rim;             // the top, when it is intact
  double max_diameter_mm = 0;
  // The outer wall's median spread of radii at a height: a wheel-made wall's is a fraction of
  // a millimetre; over 2 % of the radius (and 0.5 mm), the object is no body of revolution.
  double roundness_mm = 0;
  double spacing_mm = 0;
};

// The axis only. `points` with outward unit normals; `use` flags the points to fit (empty:
// all; a sherd's breaks are best left out).
AxisFit FitAxis(const PointCloud& points, const std::vector<std::uint8_t>& use, const ProfileOptions& options = {},
                const Axis* start = nullptr);

// The whole profile. `intact` flags points on the vessel's own surface (empty: all), which
// the axis is fitted to and which decide whether an end is a lip or a base (intact) or a
// break. The axis points to the intact end, the rim; with both ends intact, to the open one
// (a mouth, where a base's floor covers the axis); else along `up` (the model's up).
VesselProfile MeasureProfile(const PointCloud& points, const std::vector<std::uint8_t>& intact, double spacing_mm,
                             const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ(), const ProfileOptions& options = {});

// Angle between two axes' directions, ignoring their sign (degrees).
double AxisAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace sherd
