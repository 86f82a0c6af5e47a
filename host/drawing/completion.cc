// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/drawing/completion.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/base/error.h"
#include "common/geometry/knn.h"

namespace sherd {

void CompletionOptions::Check() const {
  SHERD_CHECK_INPUT(step_mm >= 0 && gap_mm >= 0, "completion: step and gap must be >= 0 (0: automatic)");
  profile.Check();
}

namespace {

struct Frame {
  Eigen::Vector3d o, d, e1, e2;  // axis point and direction, two directions across it
};

Frame AxisFrame(const Axis& a) {
  Frame f{a.point, a.direction.normalized(), {}, {}};
  f.e1 = f.d.unitOrthogonal();
  f.e2 = f.d.cross(f.e1);
  return f;
}

// The wall's slope dr/dz at profile point k, from its neighbours.
double Slope(const std::vector<ProfilePoint>& wall, std::size_t k) {
  const std::size_t a = k > 0 ? k - 1 : k, b = k + 1 < wall.size() ? k + 1 : k;
  const double dz = wall[b].z - wall[a].z;
  return dz > 0 ? (wall[b].r - wall[a].r) / dz : 0.0;
}

// The wall every `step` along the axis, linear between its bins (which are twice the
// spacing apart); across a gap wider than `max_gap` nothing is made up.
std::vector<ProfilePoint> Resample(const std::vector<ProfilePoint>& wall, double step, double max_gap) {
  std::vector<ProfilePoint> out;
  for (std::size_t k = 0; k + 1 < wall.size(); ++k) {
    const ProfilePoint &a = wall[k], &b = wall[k + 1];
    if (b.z - a.z > max_gap) {
      out.push_back(a);
      continue;
    }
    for (double z = a.z; z < b.z; z += step) {
      const double t = (z - a.z) / (b.z - a.z);
      out.push_back({z, a.r + t * (b.r - a.r), a.spread});
    }
  }
  if (!wall.empty()) out.push_back(wall.back());
  return out;
}

struct WallSamples {
  long total = 0, missing = 0;
};

// One wall revolved at every `step` along each circle; the samples no piece point is near go
// to the ghost. `outward` +1 for the outer wall (normals away from the axis), -1 the inner.
WallSamples Revolve(const std::vector<ProfilePoint>& wall, const Frame& f, double step, double gap, int outward,
                    const KnnIndex& pieces, PointCloud* ghost) {
  WallSamples s;
  const float gap2 = float(gap * gap);
  for (std::size_t k = 0; k < wall.size(); ++k) {
    const ProfilePoint& p = wall[k];
    const int n = std::max(8, int(std::ceil(2 * std::numbers::pi * p.r / step)));
    const double slope = Slope(wall, k);
    for (int i = 0; i < n; ++i) {
      const double t = 2 * std::numbers::pi * i / n;
      const Eigen::Vector3d radial = std::cos(t) * f.e1 + std::sin(t) * f.e2;
      const Eigen::Vector3f x = (f.o + p.z * f.d + p.r * radial).cast<float>();
      ++s.total;
      std::uint32_t id;
      float d2;
      if (pieces.NearestWithin(x, gap2, &id, &d2)) continue;
      ++s.missing;
      ghost->positions.push_back(x);
      ghost->normals.push_back((outward * (radial - slope * f.d).normalized()).cast<float>());
    }
  }
  return s;
}

// The volume the inner wall holds from its lowest point up to the lip (a frustum per bin).
std::optional<double> Capacity(const VesselProfile& p) {
  if (!p.rim || p.inner.size() < 2 || p.outer.empty()) return std::nullopt;
  const double outer_span = p.outer.back().z - p.outer.front().z;
  if (p.inner.back().z - p.inner.front().z < 0.8 * outer_span) return std::nullopt;  // the inside is not seen
  double v = 0;
  for (std::size_t k = 1; k < p.inner.size(); ++k) {
    const double h = p.inner[k].z - p.inner[k - 1].z, a = p.inner[k - 1].r, b = p.inner[k].r;
    v += std::numbers::pi * h * (a * a + a * b + b * b) / 3;
  }
  return v / 1000;  // mm^3 to ml
}

}  // namespace

Completion CompleteBySymmetry(const PointCloud& pieces, const std::vector<std::uint8_t>& intact, double spacing_mm,
                              const CompletionOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(pieces.HasNormals() && spacing_mm > 0, "completion: the pieces need normals and a spacing");
  Completion c;
  c.profile = MeasureProfile(pieces, intact, spacing_mm, Eigen::Vector3d::UnitZ(), o.profile);
  if (!c.profile.fit.ok || c.profile.outer.size() < 3) {
    c.why = c.profile.fit.ok ? "too short a profile to revolve" : c.profile.fit.why;
    return c;
  }
  // The pieces' own density, so the ghost's splats close as theirs do in the pictures.
  const double step = o.step_mm > 0 ? o.step_mm : std::max(0.5, spacing_mm);
  const double gap = o.gap_mm > 0 ? o.gap_mm : std::max(2.0, 2 * step);
  const Frame f = AxisFrame(c.profile.fit.axis);
  const KnnIndex index(pieces.positions);
  const double max_gap = 4 * gap;
  const WallSamples outer = Revolve(Resample(c.profile.outer, step, max_gap), f, step, gap, +1, index, &c.ghost);
  c.outer_points = c.ghost.size();
  Revolve(Resample(c.profile.inner, step, max_gap), f, step, gap, -1, index, &c.ghost);
  c.missing_share = double(outer.missing) / double(std::max(1L, outer.total));
  c.height_mm = c.profile.outer.back().z - c.profile.outer.front().z;
  c.capacity_ml = Capacity(c.profile);
  c.ok = true;
  return c;
}

}  // namespace sherd
