// SPDX-License-Identifier: GPL-3.0-or-later
// MeasureProfile (profile.h): the walls' radii along the axis, the ends, the bootstrap.
#include <algorithm>
#include <cmath>
#include <random>

#include "common/base/error.h"
#include "host/drawing/profile.h"

namespace sherd {
namespace {

enum Side : std::uint8_t { kCap, kOuter, kInner };

struct Cylindrical {
  std::vector<double> z, r;
  std::vector<std::uint8_t> side;
};

Cylindrical ToCylindrical(const PointCloud& pts, const Axis& ax) {
  Cylindrical c;
  c.z.resize(pts.size()), c.r.resize(pts.size()), c.side.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d d = pts.positions[i].cast<double>() - ax.point;
    c.z[i] = d.dot(ax.direction);
    const Eigen::Vector3d radial = d - c.z[i] * ax.direction;
    c.r[i] = radial.norm();
    const double nr = c.r[i] > 1e-9 ? pts.normals[i].cast<double>().dot(radial / c.r[i]) : 0;
    c.side[i] = nr > 0.3 ? kOuter : nr < -0.3 ? kInner : kCap;
  }
  return c;
}

double Median(std::vector<double> v) {
  auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::vector<ProfilePoint> Wall(const Cylindrical& c, const std::vector<std::uint8_t>& keep, Side side, double z0,
                               double bin) {
  std::vector<std::vector<std::size_t>> bins;
  for (std::size_t i = 0; i < c.z.size(); ++i) {
    if (!keep[i] || c.side[i] != side) continue;
    const std::size_t b = std::size_t(std::max(0.0, (c.z[i] - z0) / bin));
    if (b >= bins.size()) bins.resize(b + 1);
    bins[b].push_back(i);
  }
  std::vector<ProfilePoint> out;
  for (const auto& members : bins) {
    if (members.size() < 3) continue;
    std::vector<double> z, r, dev;
    for (const auto i : members) z.push_back(c.z[i]), r.push_back(c.r[i]);
    const double rm = Median(r);
    for (const double x : r) dev.push_back(std::abs(x - rm));
    out.push_back({Median(z), rm, 1.4826 * Median(dev)});
  }
  return out;
}

// The outer points' spread about the profile at their height (robust sigma): a handle or a
// stamp is a minority, a stone's lumps are everywhere.
double Roundness(const Cylindrical& c, const std::vector<std::uint8_t>& keep, const std::vector<ProfilePoint>& outer,
                 double bin) {
  if (outer.empty()) return 0;
  std::vector<double> dev;
  for (std::size_t i = 0; i < c.z.size(); ++i) {
    if (!keep[i] || c.side[i] != kOuter) continue;
    const auto it = std::lower_bound(outer.begin(), outer.end(), c.z[i],
                                     [](const ProfilePoint& q, double z) { return q.z < z; });
    const ProfilePoint& q = it == outer.end() ? outer.back() : *it;
    if (std::abs(q.z - c.z[i]) < bin) dev.push_back(std::abs(c.r[i] - q.r));
  }
  return dev.empty() ? 0 : 1.4826 * Median(dev);
}

double DistanceToPolyline(const ProfilePoint& q, const std::vector<ProfilePoint>& line) {
  double best = INFINITY;
  for (std::size_t k = 0; k + 1 < line.size(); ++k) {
    const Eigen::Vector2d a(line[k].r, line[k].z), b(line[k + 1].r, line[k + 1].z), p(q.r, q.z);
    const double t = std::clamp((p - a).dot(b - a) / std::max(1e-12, (b - a).squaredNorm()), 0.0, 1.0);
    best = std::min(best, (a + t * (b - a) - p).norm());
  }
  if (line.size() == 1) best = std::hypot(q.r - line[0].r, q.z - line[0].z);
  return best;
}

// The outer wall's radius at an end: a parabola r(z) through the outer points between
// `window` and four windows from it, extrapolated to the end's height (the lip's top, the
// base's foot). The last window is left out: there a lip rounds over.
double EndRadius(const Cylindrical& c, const std::vector<std::uint8_t>& keep, double z_end, double window, int sign) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  double rmax = 0;
  int n = 0;
  for (std::size_t i = 0; i < c.z.size(); ++i) {
    const double depth = sign * (z_end - c.z[i]);
    if (!keep[i] || depth > 4 * window || depth < 0) continue;
    rmax = std::max(rmax, c.r[i]);
    if (c.side[i] != kOuter || depth < window) continue;
    const double u = depth / window;
    const Eigen::Vector3d row(1, u, u * u);
    ata += row * row.transpose(), atb += row * c.r[i], ++n;
  }
  if (n < 12 || std::abs(ata.determinant()) < 1e-9) return rmax;
  return ata.ldlt().solve(atb)[0];
}

struct Ends {
  double top = 0, bottom = 0;
};

Ends Extent(const Cylindrical& c, const std::vector<std::uint8_t>& keep) {
  Ends e{-INFINITY, INFINITY};
  for (std::size_t i = 0; i < c.z.size(); ++i)
    if (keep[i]) e.top = std::max(e.top, c.z[i]), e.bottom = std::min(e.bottom, c.z[i]);
  return e;
}

// An end is the vessel's own (a lip, a base) when a good share of the points within
// `window` of it face along the axis and are intact surface -- or, where the segmentation
// took them for a break (splicing's takes a whole vessel's lip for a break strip), face
// along it closely, within 14 degrees on average: a lip's top is smooth, a break rough.
bool IntactEnd(const Cylindrical& c, const PointCloud& pts, const Axis& ax, const std::vector<std::uint8_t>& intact,
               double z_end, double window, int sign) {
  std::size_t near = 0, caps = 0, intact_caps = 0;
  double along = 0;
  for (std::size_t i = 0; i < c.z.size(); ++i) {
    if (sign * (z_end - c.z[i]) > window) continue;
    ++near;
    const double a = std::abs(pts.normals[i].cast<double>().dot(ax.direction));
    if (a <= 0.8) continue;
    ++caps, along += a;
    intact_caps += intact.empty() || intact[i];
  }
  if (near == 0) return false;
  const bool enough = double(caps) >= 0.3 * double(near);
  return (enough && double(intact_caps) >= 0.3 * double(near)) || (enough && along / double(caps) >= 0.97);
}

// A vessel's mouth is open: near the rim no point lies close to the axis, where a base's
// floor covers it.
bool OpenEnd(const Cylindrical& c, double z_end, double window, int sign) {
  double rmax = 0;
  for (std::size_t i = 0; i < c.z.size(); ++i)
    if (sign * (z_end - c.z[i]) <= window) rmax = std::max(rmax, c.r[i]);
  std::size_t near = 0, central = 0;
  for (std::size_t i = 0; i < c.z.size(); ++i)
    if (sign * (z_end - c.z[i]) <= window) ++near, central += c.r[i] < 0.3 * rmax;
  return central * 100 < near;
}

// A base's diameter is its resting edge's: the outer wall where it meets the ground, within
// a window of the end (the 90th percentile of the radii there, for noise). A foot ring
// bulges above it, so the rim's extrapolation would miss it by millimetres.
double BaseRadius(const Cylindrical& c, const std::vector<std::uint8_t>& keep, double z_end, double window) {
  std::vector<double> r;
  for (std::size_t i = 0; i < c.z.size(); ++i)
    if (keep[i] && c.side[i] == kOuter && c.z[i] - z_end <= window) r.push_back(c.r[i]);
  if (r.size() < 12) return EndRadius(c, keep, z_end, window, -1);
  std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(r.size() * 9 / 10), r.end());
  return r[r.size() * 9 / 10];
}

void MeasureEnds(const Cylindrical& c, const std::vector<std::uint8_t>& keep, double window, VesselProfile* p) {
  const Ends e = Extent(c, keep);
  p->top.z = e.top, p->bottom.z = e.bottom;
  p->top.diameter_mm = 2 * EndRadius(c, keep, e.top, window, 1);
  p->bottom.diameter_mm = 2 * BaseRadius(c, keep, e.bottom, window);
}

double StdDev(const std::vector<double>& v) {
  if (v.size() < 2) return 0;
  double m = 0, s = 0;
  for (const double x : v) m += x;
  m /= double(v.size());
  for (const double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / double(v.size() - 1));
}

// Resampled points, the axis refitted from the estimate, the ends measured again.
void Bootstrap(const PointCloud& pts, const std::vector<std::uint8_t>& intact, const std::vector<std::uint8_t>& keep,
               double window, const ProfileOptions& o, VesselProfile* p) {
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<std::size_t> any(0, pts.size() - 1);
  std::vector<double> angle, top, bottom;
  ProfileOptions quick = o;
  quick.iterations = std::min(o.iterations, 8);
  for (int b = 0; b < o.bootstrap; ++b) {
    std::vector<std::uint8_t> use(pts.size(), 0);
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const std::size_t i = any(rng);
      use[i] = intact.empty() || intact[i];
    }
    const AxisFit f = FitAxis(pts, use, quick, &p->fit.axis);
    Axis ax = f.axis;
    if (ax.direction.dot(p->fit.axis.direction) < 0) ax.direction = -ax.direction;
    angle.push_back(AxisAngleDeg(ax.direction, p->fit.axis.direction));
    VesselProfile q;
    std::vector<std::uint8_t> k2 = keep;
    for (std::size_t i = 0; i < pts.size(); ++i) k2[i] = keep[i] && use[i];
    MeasureEnds(ToCylindrical(pts, ax), k2, window, &q);
    top.push_back(q.top.diameter_mm), bottom.push_back(q.bottom.diameter_mm);
  }
  // The angles are all >= 0: their RMS is the direction's spread.
  double sq = 0;
  for (const double a : angle) sq += a * a;
  p->axis_uncertainty_deg = angle.empty() ? 0 : std::sqrt(sq / double(angle.size()));
  p->top.uncertainty_mm = StdDev(top), p->bottom.uncertainty_mm = StdDev(bottom);
}

}  // namespace

VesselProfile MeasureProfile(const PointCloud& pts, const std::vector<std::uint8_t>& intact, double spacing,
                             const Eigen::Vector3d& up, const ProfileOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(spacing > 0, "profile: the spacing must be positive");
  VesselProfile p;
  p.spacing_mm = spacing;
  p.fit = FitAxis(pts, intact, o);
  if (!p.fit.ok) return p;
  const double window = 1.5 * spacing, bin = o.bin_mm > 0 ? o.bin_mm : 2 * spacing;
  // Orientation: towards the one intact end (the rim), else along `up`.
  Cylindrical c = ToCylindrical(pts, p.fit.axis);
  std::vector<std::uint8_t> all(pts.size(), 1);
  const Ends e = Extent(c, all);
  const bool top_ok = IntactEnd(c, pts, p.fit.axis, intact, e.top, window, 1);
  const bool bottom_ok = IntactEnd(c, pts, p.fit.axis, intact, e.bottom, window, -1);
  // Both ends the vessel's own (a whole vessel, an assembly): the rim is the open one. One
  // end alone: the rim, unless it is closed -- a base, whose floor covers the axis (pieces
  // that lack the neck) -- and then the axis points away from it.
  const bool top_open = OpenEnd(c, e.top, window, 1), bottom_open = OpenEnd(c, e.bottom, window, -1);
  const bool one_base = top_ok != bottom_ok && !(top_ok ? top_open : bottom_open);
  const bool flip = one_base                              ? top_ok
                    : top_ok != bottom_ok                 ? bottom_ok
                    : top_ok && top_open != bottom_open ? bottom_open
                                                        : p.fit.axis.direction.dot(up) < 0;
  if (flip) p.fit.axis.direction = -p.fit.axis.direction, c = ToCylindrical(pts, p.fit.axis);
  // The profile: intact points that lie on the surface of revolution (not a handle's).
  std::vector<std::uint8_t> keep(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) keep[i] = (intact.empty() || intact[i]) && p.fit.weight[i] > 0.5f;
  const Ends k = Extent(c, keep);
  p.outer = Wall(c, keep, kOuter, k.bottom, bin);
  p.inner = Wall(c, keep, kInner, k.bottom, bin);
  for (const auto& q : p.outer) p.thickness.push_back(p.inner.empty() ? 0 : DistanceToPolyline(q, p.inner));
  for (const auto& q : p.outer) p.max_diameter_mm = std::max(p.max_diameter_mm, 2 * q.r);
  p.roundness_mm = Roundness(c, keep, p.outer, bin);
  if (!p.outer.empty()) {
    std::vector<double> radius;
    for (const auto& q : p.outer) radius.push_back(q.r);
    if (p.roundness_mm > std::max(spacing, 0.02 * Median(radius))) {
      p.fit.ok = false;
      p.fit.why = Cat("the walls are not round about the best axis: their radii spread ", p.roundness_mm,
                      " mm about the profile, ", 100 * p.roundness_mm / Median(radius), " % of the radius");
      return p;
    }
  }
  // The ends are measured on every point of revolution, breaks' labels or not: the
  // segmentation may take a lip's top for a break strip, and its height is the rim's.
  std::vector<std::uint8_t> round(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) round[i] = p.fit.weight[i] > 0.5f;
  MeasureEnds(c, round, window, &p);
  p.top.intact = flip ? bottom_ok : top_ok;
  p.bottom.intact = flip ? top_ok : bottom_ok;
  if (o.bootstrap > 0) Bootstrap(pts, intact, round, window, o, &p);
  if (p.top.intact) p.rim = p.top;
  return p;
}

}  // namespace sherd
