// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/builtin_objects.h"

#include <cmath>
#include <functional>
#include <numbers>

#include "common/base/error.h"
#include "common/sim/glass_objects.h"

namespace sherd {
namespace {

constexpr double kPi = std::numbers::pi;

using PointFn = std::function<Eigen::Vector3d(int i, int j)>;

// A grid of (nu x nv) vertices, cells split into two triangles, wrapping in u if asked.
// The winding is chosen so the first cell's normal agrees with `outward` there.
void AddGrid(TriangleMesh& m, int nu, int nv, bool wrap_u, const PointFn& p,
             const Eigen::Vector3d& outward_at_first_cell, std::vector<int>* ids_out = nullptr) {
  const int base = static_cast<int>(m.vertices.size());
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) m.vertices.push_back(p(i, j).cast<float>());
  auto id = [&](int i, int j) { return base + j * nu + (wrap_u ? i % nu : i); };
  const int cells_u = wrap_u ? nu : nu - 1;
  const Eigen::Vector3f a = m.vertices[id(0, 0)], b = m.vertices[id(1, 0)], c = m.vertices[id(0, 1)];
  const bool flip = (b - a).cross(c - a).cast<double>().dot(outward_at_first_cell) < 0;
  for (int j = 0; j + 1 < nv; ++j)
    for (int i = 0; i < cells_u; ++i) {
      Eigen::Vector3i t1(id(i, j), id(i + 1, j), id(i, j + 1));
      Eigen::Vector3i t2(id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
      if (flip) {
        std::swap(t1[1], t1[2]);
        std::swap(t2[1], t2[2]);
      }
      m.triangles.push_back(t1);
      m.triangles.push_back(t2);
    }
  if (ids_out) {
    ids_out->clear();
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) ids_out->push_back(id(i, j));
  }
}

// Closes a ring of vertex ids with a fan around a new centre vertex facing `outward`.
void AddCap(TriangleMesh& m, const std::vector<int>& ring, const Eigen::Vector3d& center,
            const Eigen::Vector3d& outward) {
  const int c = static_cast<int>(m.vertices.size());
  m.vertices.push_back(center.cast<float>());
  const int n = static_cast<int>(ring.size());
  const Eigen::Vector3f a = m.vertices[c], b = m.vertices[ring[0]], d = m.vertices[ring[1]];
  const bool flip = (b - a).cross(d - a).cast<double>().dot(outward) < 0;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3i t(c, ring[i], ring[(i + 1) % n]);
    if (flip) std::swap(t[1], t[2]);
    m.triangles.push_back(t);
  }
}

double Smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Catmull-Rom through (z, r) control points, evaluated at z (z increasing).
double Profile(double z) {
  static const double P[][2] = {{0, 24},   {4, 25},   {8, 21},   {15, 26},  {35, 42},
                                {60, 50},  {85, 46},  {105, 32}, {118, 19}, {130, 17},
                                {140, 19}, {146, 24}, {150, 26}};
  const int n = sizeof(P) / sizeof(P[0]);
  int k = 0;
  while (k < n - 2 && z > P[k + 1][0]) ++k;
  const double z0 = P[k][0], z1 = P[k + 1][0];
  const double t = std::clamp((z - z0) / (z1 - z0), 0.0, 1.0);
  const double rm = P[std::max(k - 1, 0)][1], r0 = P[k][1], r1 = P[k + 1][1], r2 = P[std::min(k + 2, n - 1)][1];
  const double t2 = t * t, t3 = t2 * t;
  return 0.5 * (2 * r0 + (-rm + r1) * t + (2 * rm - 5 * r0 + 4 * r1 - r2) * t2 + (-rm + 3 * r0 - 3 * r1 + r2) * t3);
}

// Decoration of the outer wall: raised band with bosses, fluting, an incised groove.
double Relief(double theta, double z, double relief) {
  const double band = Smoothstep(70, 72, z) * (1 - Smoothstep(93, 95, z));
  const double bosses = 0.5 + 0.5 * std::cos(24 * theta) * std::cos(2 * kPi * (z - 82.5) / 25);
  const double flutes = 0.35 * Smoothstep(20, 24, z) * (1 - Smoothstep(42, 46, z)) * std::abs(std::sin(16 * theta));
  const double groove = -0.6 * std::exp(-std::pow((z - 100) / 0.8, 2));
  return relief * band * (0.4 + 0.6 * bosses) + flutes + groove;
}

// A potter's stamp: a round boss on the body at one angle only. Everything else about the
// vessel repeats every half turn, so without it the two handles would make its pose
// ambiguous by 180 degrees, as no real pot is.
double Stamp(double theta, double z, double height) {
  const double theta0 = kPi / 2, z0 = 50, radius = 7;
  const double dtheta = std::remainder(theta - theta0, 2 * kPi);
  const double ds = std::hypot(Profile(z0) * dtheta, z - z0);
  return height * (1 - Smoothstep(radius - 1.5, radius, ds));
}

Rgb Paint(double theta, double z) {
  const Rgb clay{192, 112, 72}, black{38, 30, 26};
  if (z > 60 && z < 67) return black;                               // a black band
  if (z > 72 && z < 93 && std::sin(6 * theta) > 0.55) return black; // panels in the relief band
  if (z > 108 && z < 111) return black;
  return clay;
}

void AddHandle(TriangleMesh& m, double theta0) {
  // A tube along a cubic Bezier in the (r, z) half-plane at angle theta0, its ends buried
  // in the neck and the shoulder.
  const Eigen::Vector2d P0(15.5, 131), P1(40, 143), P2(50, 116), P3(41, 90);
  auto bez = [&](double t) {
    const double s = 1 - t;
    return Eigen::Vector2d(s * s * s * P0 + 3 * s * s * t * P1 + 3 * s * t * t * P2 + t * t * t * P3);
  };
  const Eigen::Vector3d radial(std::cos(theta0), std::sin(theta0), 0), tangent(-std::sin(theta0), std::cos(theta0), 0);
  auto to3 = [&](const Eigen::Vector2d& rz) { return Eigen::Vector3d(rz.x() * radial + rz.y() * Eigen::Vector3d::UnitZ()); };
  const int ns = 80, nphi = 24;
  const double rho = 4.5;
  auto frame = [&](int j, Eigen::Vector3d* c, Eigen::Vector3d* n, Eigen::Vector3d* b) {
    const double t = double(j) / (ns - 1);
    *c = to3(bez(t));
    const Eigen::Vector3d d = (to3(bez(std::min(t + 1e-3, 1.0))) - to3(bez(std::max(t - 1e-3, 0.0)))).normalized();
    *b = tangent;
    *n = b->cross(d).normalized();
  };
  auto point = [&](int i, int j) {
    Eigen::Vector3d c, n, b;
    frame(j, &c, &n, &b);
    const double phi = 2 * kPi * i / nphi;
    // Slightly flattened cross-section, as handles are.
    return Eigen::Vector3d(c + rho * std::cos(phi) * n + 0.75 * rho * std::sin(phi) * b);
  };
  Eigen::Vector3d c0, n0, b0;
  frame(0, &c0, &n0, &b0);
  std::vector<int> ids;
  AddGrid(m, nphi, ns, true, point, point(0, 0) - c0, &ids);
  const Rgb clay{192, 112, 72};
  m.colors.resize(m.vertices.size(), clay);
  std::vector<int> first(ids.begin(), ids.begin() + nphi), last(ids.end() - nphi, ids.end());
  Eigen::Vector3d c1, n1, b1;
  frame(ns - 1, &c1, &n1, &b1);
  AddCap(m, first, c0, c0 - to3(bez(0.01)));
  AddCap(m, last, c1, c1 - to3(bez(0.99)));
  m.colors.resize(m.vertices.size(), clay);
}

}  // namespace

TriangleMesh MakeAmphora(const AmphoraOptions& o) {
  SHERD_CHECK_INPUT(o.segments >= 16 && o.rows >= 16, "amphora resolution too small");
  SHERD_CHECK_INPUT(o.wall_mm > 0.5 && o.wall_mm < 10, "amphora wall must be 0.5..10 mm");
  TriangleMesh m;
  const double height = 150, floor_z = o.wall_mm + 1;
  const int nu = o.segments, nv = o.rows;
  auto theta = [&](int i) { return 2 * kPi * i / nu; };
  // Outer wall, z from 0 to the lip.
  std::vector<int> outer;
  auto outer_pt = [&](int i, int j) {
    const double z = height * j / (nv - 1), r = Profile(z) + Relief(theta(i), z, o.relief_mm) +
                                                     (o.stamp ? Stamp(theta(i), z, o.relief_mm) : 0);
    return Eigen::Vector3d(r * std::cos(theta(i)), r * std::sin(theta(i)), z);
  };
  AddGrid(m, nu, nv, true, outer_pt, Eigen::Vector3d(1, 0, 0), &outer);
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) m.colors.push_back(Paint(theta(i), height * j / (nv - 1)));
  // Inner wall, from the floor up to the lip, a plain surface.
  const int nv_in = std::max(16, nv / 2), nu_in = std::max(16, nu / 2);
  std::vector<int> inner;
  auto inner_pt = [&](int i, int j) {
    const double z = floor_z + (height - floor_z) * j / (nv_in - 1);
    const double r = std::max(2.0, Profile(z) - o.wall_mm);
    const double t = 2 * kPi * i / nu_in;
    return Eigen::Vector3d(r * std::cos(t), r * std::sin(t), z);
  };
  AddGrid(m, nu_in, nv_in, true, inner_pt, Eigen::Vector3d(-1, 0, 0), &inner);
  m.colors.resize(m.vertices.size(), Rgb{150, 86, 56});
  // Lip: an annulus joining the outer and inner top rings (different resolutions, so a
  // strip of triangles walking both rings by angle).
  const int o_top = (nv - 1) * nu, i_top = (nv_in - 1) * nu_in;
  {
    int a = 0, b = 0;
    while (a < nu || b < nu_in) {
      const double ta = double(a + 1) / nu, tb = double(b + 1) / nu_in;
      const int oa = outer[o_top + a % nu], ob = inner[i_top + b % nu_in];
      if (b >= nu_in || (a < nu && ta <= tb)) {
        m.triangles.emplace_back(oa, outer[o_top + (a + 1) % nu], ob);
        ++a;
      } else {
        m.triangles.emplace_back(oa, inner[i_top + (b + 1) % nu_in], ob);
        ++b;
      }
    }
  }
  // Floor inside and base outside.
  AddCap(m, std::vector<int>(inner.begin(), inner.begin() + nu_in), Eigen::Vector3d(0, 0, floor_z), Eigen::Vector3d::UnitZ());
  AddCap(m, std::vector<int>(outer.begin(), outer.begin() + nu), Eigen::Vector3d(0, 0, 0), -Eigen::Vector3d::UnitZ());
  m.colors.resize(m.vertices.size(), Rgb{150, 86, 56});
  if (o.handles) {
    AddHandle(m, 0);
    AddHandle(m, kPi);
  }
  m.Check();
  return m;
}

std::vector<Crease> AmphoraCreases(const AmphoraOptions& o) {
  auto at = [&](double theta, double z, double r) { return Eigen::Vector3d(r * std::cos(theta), r * std::sin(theta), z); };
  std::vector<Crease> out;
  for (int k = 0; k < 32; ++k) {
    const double theta = kPi * k / 16;
    Crease c;
    for (double z = 24; z <= 42 + 1e-9; z += 0.5) c.points.push_back(at(theta, z, Profile(z) + Relief(theta, z, o.relief_mm)));
    out.push_back(std::move(c));
  }
  auto ring = [&](double z, double r, bool valley) {
    Crease c;
    c.valley = valley;
    const int n = int(std::ceil(2 * kPi * r / 0.5));
    for (int i = 0; i < n; ++i) c.points.push_back(at(2 * kPi * i / n, z, r));
    out.push_back(std::move(c));
  };
  ring(100, Profile(100) + Relief(0, 100, o.relief_mm), true);
  ring(150, Profile(150), false);
  ring(150, Profile(150) - o.wall_mm, false);
  return out;
}

namespace {

// Smooth 1-D periodic noise: a sum of sines with seeded phases and 1/f amplitudes.
struct PeriodicNoise {
  std::vector<double> phase;
  explicit PeriodicNoise(std::uint64_t seed, int octaves = 24) {
    std::uint64_t s = seed;
    for (int k = 0; k < octaves; ++k) {
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      phase.push_back(double(s >> 11) * 0x1.0p-53 * 2 * kPi);
    }
  }
  // phi in radians, d a second coordinate mixed in with its own frequency.
  double operator()(double phi, double d = 0) const {
    double v = 0, norm = 0;
    for (std::size_t k = 0; k < phase.size(); ++k) {
      const double f = double(k + 2), a = 1.0 / std::pow(f, 0.9);
      v += a * std::sin(f * phi + phase[k] + d * (1.3 + 0.7 * std::sin(phase[k])) * f * 0.35);
      norm += a * a;
    }
    return v / std::sqrt(2 * norm / 2);
  }
};

}  // namespace

TriangleMesh MakeSherd(const SherdOptions& o) {
  SHERD_CHECK_INPUT(o.thickness_mm > 1 && o.thickness_mm < o.curvature_radius_mm / 2,
                    "sherd thickness must be > 1 mm and < half the curvature radius");
  SHERD_CHECK_INPUT(o.rings >= 4 && o.segments >= 16, "sherd resolution too small");
  const PeriodicNoise outline(o.seed), rough(o.seed * 31 + 17);
  const double R = o.curvature_radius_mm, half = o.size_mm / 2;
  // Outline in the tangent plane at depth d in [0, 1] (0 outer face, 1 inner face).
  auto boundary = [&](double phi, double d) {
    const double big = 0.16 * std::sin(3 * phi + 0.3 * double(o.seed % 7)) + 0.08 * std::sin(5 * phi + 1.1);
    const double r = half * (1 + big) + 0.9 * o.roughness_mm * outline(phi) + o.roughness_mm * rough(phi * 3, d * 4);
    // The break runs slanted through the wall, as real breaks do.
    return r + 1.5 * (d - 0.5) * std::sin(2 * phi + 0.7);
  };
  // Tangent-plane (s, t) at depth d onto the spherical wall (centre below the sherd).
  auto wall = [&](double s, double t, double d) {
    const double rad = R - d * o.thickness_mm;
    const double a = s / R, b = t / R;
    Eigen::Vector3d dir(std::sin(a) * std::cos(b), std::sin(b), std::cos(a) * std::cos(b));
    double relief = 0;
    if (d == 0) {  // incised lines on the outer face
      const double m = std::fmod(std::abs(t) + 100 * 12, 12.0) - 6;
      relief = -0.5 * std::exp(-std::pow(m / 0.6, 2));
    }
    return Eigen::Vector3d((rad + relief) * dir);
  };
  const int nr = o.rings, np = o.segments, nd = std::max(6, int(std::ceil(o.thickness_mm / 0.6)));
  TriangleMesh m;
  auto face_pt = [&](double d) {
    return [&, d](int i, int j) {
      const double phi = 2 * kPi * i / np, rho = double(j + 1) / nr;
      const double r = rho * boundary(phi, d);
      return wall(r * std::cos(phi), r * std::sin(phi), d);
    };
  };
  std::vector<int> outer, inner;
  AddGrid(m, np, nr, true, face_pt(0), Eigen::Vector3d::UnitZ(), &outer);
  AddGrid(m, np, nr, true, face_pt(1), -Eigen::Vector3d::UnitZ(), &inner);
  AddCap(m, std::vector<int>(outer.begin(), outer.begin() + np), wall(0, 0, 0), Eigen::Vector3d::UnitZ());
  AddCap(m, std::vector<int>(inner.begin(), inner.begin() + np), wall(0, 0, 1), -Eigen::Vector3d::UnitZ());
  // Fracture face: rows between the two outer rings, sharing their vertices so the
  // fragment is closed.
  const int base = static_cast<int>(m.vertices.size());
  for (int k = 1; k < nd; ++k) {
    const double d = double(k) / nd;
    for (int i = 0; i < np; ++i) {
      const double phi = 2 * kPi * i / np, r = boundary(phi, d);
      m.vertices.push_back(wall(r * std::cos(phi), r * std::sin(phi), d).cast<float>());
    }
  }
  auto ring_id = [&](int k, int i) {
    i %= np;
    if (k == 0) return outer[(nr - 1) * np + i];
    if (k == nd) return inner[(nr - 1) * np + i];
    return base + (k - 1) * np + i;
  };
  for (int k = 0; k < nd; ++k)
    for (int i = 0; i < np; ++i) {
      // Outward is away from the axis: ring order is counter-clockwise seen from +z and
      // k runs down through the wall.
      m.triangles.emplace_back(ring_id(k, i), ring_id(k + 1, i), ring_id(k, i + 1));
      m.triangles.emplace_back(ring_id(k, i + 1), ring_id(k + 1, i), ring_id(k + 1, i + 1));
    }
  // Stand it on the platter: lowest point at z = 0, centred on the axis.
  const BoundingBox b = m.Bounds();
  const Eigen::Vector3f shift(float(-(b.min.x() + b.max.x()) / 2), float(-(b.min.y() + b.max.y()) / 2), float(-b.min.z()));
  for (auto& v : m.vertices) v += shift;
  m.colors.assign(m.vertices.size(), Rgb{186, 120, 84});
  m.Check();
  return m;
}

namespace {

// Relief on the unit sphere: plane waves along seeded directions, amplitude falling with
// frequency (1/f), so no rotation maps the surface onto itself.
struct SphereRelief {
  std::vector<Eigen::Vector3d> direction;
  std::vector<double> frequency, phase, amplitude;
  explicit SphereRelief(std::uint64_t seed) {
    std::uint64_t s = seed;
    auto next = [&s] {
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      return double(s >> 11) * 0x1.0p-53;
    };
    for (int k = 0; k < 48; ++k) {
      const double z = 2 * next() - 1, a = 2 * kPi * next(), r = std::sqrt(1 - z * z);
      direction.emplace_back(r * std::cos(a), r * std::sin(a), z);
      frequency.push_back(1.5 + 22 * std::pow(double(k) / 47, 2));
      phase.push_back(2 * kPi * next());
      amplitude.push_back(0.09 / frequency.back());
    }
  }
  double operator()(const Eigen::Vector3d& u) const {
    double v = 0;
    for (std::size_t k = 0; k < direction.size(); ++k) v += amplitude[k] * std::sin(frequency[k] * direction[k].dot(u) + phase[k]);
    return v;
  }
};

}  // namespace

TriangleMesh MakeStone(const StoneOptions& o) {
  SHERD_CHECK_INPUT(o.rows >= 8 && o.segments >= 16, "stone resolution too small");
  SHERD_CHECK_INPUT(o.width_mm > 0 && o.depth_mm > 0 && o.height_mm > 0, "stone size must be positive");
  const SphereRelief relief(o.seed);
  const Eigen::Vector3d half(o.width_mm / 2, o.depth_mm / 2, o.height_mm / 2);
  TriangleMesh m;
  auto vertex = [&](double polar, double azimuth) {
    const Eigen::Vector3d u(std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth), std::cos(polar));
    m.vertices.push_back((u.cwiseProduct(half) * (1 + relief(u))).cast<float>());
  };
  vertex(0, 0);  // north pole
  for (int r = 1; r < o.rows; ++r)
    for (int k = 0; k < o.segments; ++k) vertex(kPi * r / o.rows, 2 * kPi * k / o.segments);
  vertex(kPi, 0);  // south pole
  const int south = int(m.vertices.size()) - 1;
  auto at = [&](int r, int k) { return 1 + (r - 1) * o.segments + (k % o.segments); };
  for (int k = 0; k < o.segments; ++k) {
    m.triangles.emplace_back(0, at(1, k), at(1, k + 1));
    m.triangles.emplace_back(south, at(o.rows - 1, k + 1), at(o.rows - 1, k));
    for (int r = 1; r + 1 < o.rows; ++r) {
      m.triangles.emplace_back(at(r, k), at(r + 1, k), at(r + 1, k + 1));
      m.triangles.emplace_back(at(r, k), at(r + 1, k + 1), at(r, k + 1));
    }
  }
  float low = m.vertices[0].z();
  for (const auto& v : m.vertices) low = std::min(low, v.z());
  for (auto& v : m.vertices) v.z() -= low;  // standing on z = 0
  m.ComputeVertexNormals();
  return m;
}

TriangleMesh MakeBowl(const BowlOptions& o) {
  SHERD_CHECK_INPUT(o.wall_mm > 0.5 && o.wall_mm < o.depth_mm / 2 && o.depth_mm < o.radius_mm * 1.5,
                    "bowl: wall, depth and radius do not make a bowl");
  SHERD_CHECK_INPUT(o.segments >= 16 && o.rows >= 8, "bowl resolution too small");
  TriangleMesh m;
  const int nu = o.segments, nv = o.rows;
  const double foot = 0.35, inner0 = 0.02;  // polar angles where the outside's foot and the inside's floor begin
  auto ring = [&](double r, double z, int i) {
    const double t = 2 * kPi * i / nu;
    return Eigen::Vector3d(r * std::cos(t), r * std::sin(t), z);
  };
  // Outside: the foot ring on z = 0 up to the rim; inside: from near the floor's centre.
  auto outer_pt = [&](int i, int j) {
    const double a = foot + (kPi / 2 - foot) * j / (nv - 1);
    return ring(o.radius_mm * std::sin(a), o.depth_mm * (std::cos(foot) - std::cos(a)) / std::cos(foot), i);
  };
  auto inner_pt = [&](int i, int j) {
    const double a = inner0 + (kPi / 2 - inner0) * j / (nv - 1);
    return ring((o.radius_mm - o.wall_mm) * std::sin(a), o.wall_mm + (o.depth_mm - o.wall_mm) * (1 - std::cos(a)), i);
  };
  std::vector<int> outer, inner;
  AddGrid(m, nu, nv, true, outer_pt, Eigen::Vector3d(1, 0, -1), &outer);
  AddGrid(m, nu, nv, true, inner_pt, Eigen::Vector3d(-1, 0, 1), &inner);
  const int top = (nv - 1) * nu;
  for (int i = 0; i < nu; ++i) {  // the rim joins the walls' top rings, facing up
    const int a = outer[top + i], b = outer[top + (i + 1) % nu], c = inner[top + i], d = inner[top + (i + 1) % nu];
    m.triangles.emplace_back(a, b, c);
    m.triangles.emplace_back(b, d, c);
  }
  AddCap(m, std::vector<int>(outer.begin(), outer.begin() + nu), Eigen::Vector3d(0, 0, 0), -Eigen::Vector3d::UnitZ());
  AddCap(m, std::vector<int>(inner.begin(), inner.begin() + nu), Eigen::Vector3d(0, 0, o.wall_mm), Eigen::Vector3d::UnitZ());
  m.colors.assign(m.vertices.size(), Rgb{168, 160, 150});  // a light glaze-less ware, albedo ~0.63
  m.Check();
  return m;
}

std::vector<std::string> BuiltinObjectNames() {
  std::vector<std::string> names = {"amphora", "sherd", "stone", "bowl", "sphere", "plane", "board"};
  for (const auto& g : GlassNames()) names.push_back(g);
  return names;
}

double SignedVolume(const TriangleMesh& m) {
  double v = 0;
  for (const auto& t : m.triangles)
    v += m.vertices[t[0]].cast<double>().dot(m.vertices[t[1]].cast<double>().cross(m.vertices[t[2]].cast<double>()));
  return v / 6;
}

}  // namespace sherd
