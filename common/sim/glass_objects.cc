// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/glass_objects.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/base/error.h"

namespace sherd {
namespace {

using Outline = std::vector<Eigen::Vector2d>;  // (r, z) points

// A Catmull-Rom curve through the control points, densely sampled.
Outline Spline(const Outline& p) {
  Outline out;
  const int n = static_cast<int>(p.size());
  for (int k = 0; k + 1 < n; ++k) {
    const Eigen::Vector2d a = p[std::size_t(std::max(k - 1, 0))], b = p[std::size_t(k)], c = p[std::size_t(k + 1)],
                          d = p[std::size_t(std::min(k + 2, n - 1))];
    for (int s = 0; s < 32; ++s) {
      const double t = s / 32.0, t2 = t * t, t3 = t2 * t;
      out.push_back(0.5 * (2 * b + (c - a) * t + (2 * a - 5 * b + 4 * c - d) * t2 + (3 * b - a - 3 * c + d) * t3));
    }
  }
  out.push_back(p.back());
  return out;
}

// The polyline again, its points `step` apart along its length, both ends kept.
Outline Resample(const Outline& p, double step) {
  double length = 0;
  for (std::size_t i = 1; i < p.size(); ++i) length += (p[i] - p[i - 1]).norm();
  const int n = std::max(2, static_cast<int>(std::ceil(length / step)) + 1);
  Outline out{p.front()};
  std::size_t seg = 1;
  double walked = 0;  // length up to p[seg - 1]
  for (int k = 1; k + 1 < n; ++k) {
    const double at = length * k / (n - 1);
    while (seg + 1 < p.size() && walked + (p[seg] - p[seg - 1]).norm() < at) walked += (p[seg] - p[seg - 1]).norm(), ++seg;
    const double len = (p[seg] - p[seg - 1]).norm();
    out.push_back(p[seg - 1] + (p[seg] - p[seg - 1]) * (len > 0 ? (at - walked) / len : 0.0));
  }
  out.push_back(p.back());
  return out;
}

// The wall about a mid-line that starts on the axis and ends at the rim: its outer face,
// a rounded lip, and its inner face back to the axis. The outer side is to the right of
// the way the mid-line runs.
Outline Wall(const Outline& mid_control, double wall) {
  const Outline mid = Resample(Spline(mid_control), 0.25);
  const double h = wall / 2;
  Outline outer, inner;
  for (std::size_t i = 0; i < mid.size(); ++i) {
    const Eigen::Vector2d t = (mid[std::min(i + 1, mid.size() - 1)] - mid[i > 0 ? i - 1 : 0]).normalized();
    const Eigen::Vector2d n(t.y(), -t.x());
    outer.push_back(mid[i] + h * n);
    inner.push_back(mid[i] - h * n);
  }
  const Eigen::Vector2d t = (mid.back() - mid[mid.size() - 2]).normalized(), n(t.y(), -t.x());
  for (int k = 1; k < 16; ++k) {
    const double a = std::numbers::pi * k / 16;
    outer.push_back(mid.back() + h * (std::cos(a) * n + std::sin(a) * t));
  }
  outer.insert(outer.end(), inner.rbegin(), inner.rend());
  outer.front().x() = outer.back().x() = 0;  // both ends on the axis
  return outer;
}

Outline WineGlass(double wall) {
  const Outline bowl = Wall({{0, 80}, {12, 82}, {24, 90}, {33, 104}, {37, 120}, {36, 138}, {32, 158}, {31, 168}}, wall);
  // Foot and stem, solid, up to where the bowl's outer face is as wide as the stem's top.
  Outline out = Resample({{0, 0}, {32, 0}, {33, 1}, {32, 2.5}, {10, 4}, {4.5, 8}, {3.5, 14}, {3.5, 66}, {5, 74}}, 0.25);
  std::size_t k = 0;
  while (k < bowl.size() && bowl[k].x() < 9) ++k;
  out.insert(out.end(), bowl.begin() + std::ptrdiff_t(k), bowl.end());
  return out;
}

Outline GlassOutline(GlassKind kind, double wall) {
  switch (kind) {
    case GlassKind::kWineGlass: return WineGlass(wall);
    case GlassKind::kBottle:
      return Wall({{0, 2}, {25, 2.5}, {32, 5}, {34, 14}, {34.5, 60}, {34.5, 120}, {33, 140}, {24, 160}, {14, 172},
                   {12, 185}, {12, 205}, {13, 210}},
                  wall);
    case GlassKind::kBeaker: return Wall({{0, 1}, {28, 1}, {33, 3}, {34, 8}, {35, 50}, {37, 100}, {38, 105}}, wall);
    case GlassKind::kGlassBowl: return Wall({{0, 2}, {20, 3.5}, {40, 10}, {55, 22}, {64, 38}, {68, 55}}, wall);
  }
  return {};
}

// The outline turned about the z axis: a ring of `segments` vertices per outline point
// but the two on the axis, which close it. Counter-clockwise outlines face outward.
TriangleMesh Revolve(Outline p, int segments) {
  double area = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& a = p[i];
    const auto& b = p[(i + 1) % p.size()];
    area += a.x() * b.y() - b.x() * a.y();
  }
  if (area < 0) std::reverse(p.begin(), p.end());
  TriangleMesh m;
  const int rows = static_cast<int>(p.size()), nu = segments;
  m.vertices.push_back(Eigen::Vector3f(0, 0, float(p.front().y())));
  for (int j = 1; j + 1 < rows; ++j)
    for (int i = 0; i < nu; ++i) {
      const double t = 2 * std::numbers::pi * i / nu;
      m.vertices.push_back(Eigen::Vector3d(p[std::size_t(j)].x() * std::cos(t), p[std::size_t(j)].x() * std::sin(t),
                                           p[std::size_t(j)].y())
                               .cast<float>());
    }
  const int last = static_cast<int>(m.vertices.size());
  m.vertices.push_back(Eigen::Vector3f(0, 0, float(p.back().y())));
  auto id = [&](int j, int i) { return j == 0 ? 0 : j == rows - 1 ? last : 1 + (j - 1) * nu + i % nu; };
  for (int j = 0; j + 1 < rows; ++j)
    for (int i = 0; i < nu; ++i) {
      if (j > 0) m.triangles.emplace_back(id(j, i), id(j, i + 1), id(j + 1, i));
      if (j + 1 < rows - 1) m.triangles.emplace_back(id(j, i + 1), id(j + 1, i + 1), id(j + 1, i));
    }
  return m;
}

}  // namespace

double GlassWall(GlassKind kind) {
  switch (kind) {
    case GlassKind::kWineGlass: return 1.5;
    case GlassKind::kBottle: return 2.5;
    case GlassKind::kBeaker: return 2;
    case GlassKind::kGlassBowl: return 3;
  }
  return 2;
}

void GlassOptions::Check() const {
  SHERD_CHECK_INPUT(wall_mm == 0 || (wall_mm >= 0.5 && wall_mm <= 6), "glass: wall_mm ", wall_mm,
                    " is outside 0.5-6 mm");
  SHERD_CHECK_INPUT(segments >= 16 && step_mm > 0.05 && step_mm <= 5, "glass: resolution out of range");
}

TriangleMesh MakeGlass(const GlassOptions& o) {
  o.Check();
  const double wall = o.wall_mm > 0 ? o.wall_mm : GlassWall(o.kind);
  TriangleMesh m = Revolve(Resample(GlassOutline(o.kind, wall), o.step_mm), o.segments);
  m.colors.assign(m.vertices.size(), Rgb{205, 205, 200});  // dusted: a matt light grey
  m.ComputeVertexNormals();
  m.Check();
  return m;
}

std::vector<std::string> GlassNames() { return {"wineglass", "bottle", "beaker", "glassbowl"}; }

GlassKind ParseGlassKind(const std::string& name) {
  if (name == "wineglass") return GlassKind::kWineGlass;
  if (name == "bottle") return GlassKind::kBottle;
  if (name == "beaker") return GlassKind::kBeaker;
  if (name == "glassbowl") return GlassKind::kGlassBowl;
  throw InputError("no glass named '" + name + "' (wineglass, bottle, beaker, glassbowl)");
}

}  // namespace sherd
