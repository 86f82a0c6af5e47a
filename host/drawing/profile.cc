// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/drawing/profile.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>

#include "common/base/error.h"
#include "common/geometry/knn.h"

namespace sherd {

void ProfileOptions::Check() const {
  SHERD_CHECK_INPUT(iterations >= 1 && iterations <= 1000, "profile: iterations must be 1..1000");
  SHERD_CHECK_INPUT(bin_mm >= 0, "profile: bin_mm must be >= 0");
  SHERD_CHECK_INPUT(bootstrap >= 0 && bootstrap <= 1000, "profile: bootstrap must be 0..1000");
  SHERD_CHECK_INPUT(min_turn_deg >= 0 && min_turn_deg < 180, "profile: min_turn_deg must be 0..180");
}

double AxisAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double c = std::min(1.0, std::abs(a.normalized().dot(b.normalized())));
  return std::acos(c) * 180 / M_PI;
}

namespace {

struct Lines {
  std::vector<Eigen::Vector3d> p, n;  // a point and the unit normal of each normal line
};

Lines Gather(const PointCloud& pts, const std::vector<std::uint8_t>& use, std::size_t max_lines) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) count += use.empty() || use[i];
  const std::size_t stride = std::max<std::size_t>(1, count / std::max<std::size_t>(1, max_lines));
  Lines l;
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!use.empty() && !use[i]) continue;
    if (k++ % stride) continue;
    l.p.push_back(pts.positions[i].cast<double>());
    l.n.push_back(pts.normals[i].cast<double>().normalized());
  }
  return l;
}

// Signed distance-like residual of a normal line from the axis: (p - a) . (n x d), zero when
// the line meets the axis, weighted by how far the normal is from the axis' direction.
double Residual(const Axis& ax, const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  return (p - ax.point).dot(n.cross(ax.direction));
}

Axis Moved(const Axis& ax, const Eigen::Vector4d& step) {
  const Eigen::Vector3d u = ax.direction.unitOrthogonal(), v = ax.direction.cross(u);
  Axis out;
  out.direction = (ax.direction + step[0] * u + step[1] * v).normalized();
  out.point = ax.point + step[2] * u + step[3] * v;
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Gauss-Newton with Cauchy weights over the lines (a numeric Jacobian: four parameters).
// Returns the robust scale.
double Refine(const Lines& l, const std::vector<int>& pick, int iterations, Axis* ax) {
  double sigma = 0;
  const double h = 1e-6;
  for (int it = 0; it < iterations; ++it) {
    std::vector<double> abs_e(pick.size());
    for (std::size_t k = 0; k < pick.size(); ++k) abs_e[k] = std::abs(Residual(*ax, l.p[pick[k]], l.n[pick[k]]));
    sigma = std::max(1e-4, 1.4826 * Median(abs_e));
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jte = Eigen::Vector4d::Zero();
    Axis plus[4], minus[4];  // the axis moved along each parameter, the same for every line
    for (int q = 0; q < 4; ++q) {
      Eigen::Vector4d d = Eigen::Vector4d::Zero();
      d[q] = h;
      plus[q] = Moved(*ax, d), minus[q] = Moved(*ax, -d);
    }
    for (const int i : pick) {
      const double e = Residual(*ax, l.p[i], l.n[i]);
      const double w = 1 / (1 + (e / (2.385 * sigma)) * (e / (2.385 * sigma)));
      Eigen::Vector4d j;
      for (int q = 0; q < 4; ++q) j[q] = (Residual(plus[q], l.p[i], l.n[i]) - Residual(minus[q], l.p[i], l.n[i])) / (2 * h);
      jtj += w * j * j.transpose();
      jte += w * j * e;
    }
    const Eigen::Vector4d step = -(jtj + 1e-9 * jtj.trace() * Eigen::Matrix4d::Identity()).ldlt().solve(jte);
    *ax = Moved(*ax, step);
    if (step.head<2>().norm() < 1e-9 && step.tail<2>().norm() < 1e-7) break;
  }
  // The point on the axis nearest the lines' centroid.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const int i : pick) c += l.p[i];
  c /= double(std::max<std::size_t>(1, pick.size()));
  ax->point += (c - ax->point).dot(ax->direction) * ax->direction;
  return sigma;
}

double Cost(const Lines& l, const std::vector<int>& pick, const Axis& ax, double sigma) {
  double cost = 0;
  for (const int i : pick) {
    const double e = Residual(ax, l.p[i], l.n[i]) / sigma;
    cost += std::log1p(e * e);
  }
  return cost;
}

// Axes to start from (Pottmann and Randrup): the line complex (c, cbar) holding the normal
// lines (n, p x n) minimises sum (c . m + cbar . n)^2, the smallest eigenvector of the
// moment matrix; a complex of pitch zero is an axis. A cylinder's normals also lie in the
// complex (0, axis), so the two smallest eigenvectors' pitch-zero combinations are tried too,
// and the direction most normal to every normal.
std::vector<Axis> Starts(const Lines& l, const std::vector<int>& pick, const Eigen::Vector3d& centre, double scale) {
  Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix3d nn = Eigen::Matrix3d::Zero();
  for (const int i : pick) {
    Eigen::Matrix<double, 6, 1> v;
    v << ((l.p[i] - centre) / scale).cross(l.n[i]), l.n[i];
    m += v * v.transpose();
    nn += l.n[i] * l.n[i].transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(m);
  std::vector<Eigen::Matrix<double, 6, 1>> complexes = {eig.eigenvectors().col(0)};
  const Eigen::Matrix<double, 6, 1> x0 = eig.eigenvectors().col(0), x1 = eig.eigenvectors().col(1);
  // pitch(t) of cos t x0 + sin t x1: c . cbar = A cos^2 + B sin cos + C sin^2 = 0.
  const double a = x0.head<3>().dot(x0.tail<3>()), c = x1.head<3>().dot(x1.tail<3>());
  const double b = x0.head<3>().dot(x1.tail<3>()) + x1.head<3>().dot(x0.tail<3>());
  for (int k = 0; k < 180; ++k) {
    const double t0 = M_PI * k / 180, t1 = M_PI * (k + 1) / 180;
    auto f = [&](double t) { return a * std::cos(t) * std::cos(t) + b * std::sin(t) * std::cos(t) + c * std::sin(t) * std::sin(t); };
    if (f(t0) * f(t1) <= 0) complexes.push_back(std::cos(t0) * x0 + std::sin(t0) * x1);
  }
  std::vector<Axis> out;
  for (const auto& x : complexes) {
    const double norm = x.head<3>().norm();
    if (norm < 1e-6) continue;
    Axis ax;
    ax.direction = x.head<3>() / norm;
    const Eigen::Vector3d cbar = x.tail<3>() / norm;
    const Eigen::Vector3d moment = cbar - ax.direction.dot(cbar) * ax.direction;
    ax.point = centre + scale * ax.direction.cross(moment);
    out.push_back(ax);
  }
  Axis perpendicular;
  perpendicular.direction = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(nn).eigenvectors().col(0);
  perpendicular.point = centre;
  out.push_back(perpendicular);
  return out;
}

// More starts, from patches: on a piece whose handle or break is a good share of it, the
// whole set's complex can be another surface's; a patch of the vessel's wall alone gives
// its axis. Patches round seeds spread over the points, each a twentieth of them.
std::vector<Axis> PatchStarts(const Lines& l, int patches) {
  std::vector<Eigen::Vector3f> pts(l.p.size());
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i] = l.p[i].cast<float>();
  const KnnIndex index(pts);
  const int k = int(std::max<std::size_t>(200, l.p.size() / 20));
  std::vector<Axis> out;
  std::vector<std::uint32_t> nb;
  std::vector<float> d2;
  for (int s = 0; s < patches; ++s) {
    const std::size_t seed = (std::size_t(s) * 2654435761u) % l.p.size();
    index.Knn(pts[seed], k, &nb, &d2);
    std::vector<int> pick(nb.begin(), nb.end());
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const int i : pick) centre += l.p[i];
    centre /= double(pick.size());
    const double scale = std::sqrt(std::max(1e-12, double(d2.back())));
    for (const Axis& a : Starts(l, pick, centre, scale)) out.push_back(a);
  }
  return out;
}

// How far the normals turn about the axis: the spread of their directions once the axial
// part is removed (a plane's normals do not turn at all, a whole vessel's by 360 degrees).
double TurnDeg(const Lines& l, const std::vector<int>& pick, const Axis& ax) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  const Eigen::Vector3d u = ax.direction.unitOrthogonal(), v = ax.direction.cross(u);
  std::vector<double> az;
  for (const int i : pick) {
    const Eigen::Vector3d r = l.p[i] - ax.point - (l.p[i] - ax.point).dot(ax.direction) * ax.direction;
    if (r.norm() < 1e-9) continue;
    az.push_back(std::atan2(r.dot(v), r.dot(u)));
    sum += Eigen::Vector2d(std::cos(az.back()), std::sin(az.back()));
  }
  if (az.empty()) return 0;
  const double mean = std::atan2(sum.y(), sum.x());
  std::vector<double> dev;
  for (const double t : az) dev.push_back(std::abs(std::remainder(t - mean, 2 * M_PI)));
  std::sort(dev.begin(), dev.end());
  return 2 * dev[dev.size() * 95 / 100] * 180 / M_PI;
}

}  // namespace

AxisFit FitAxis(const PointCloud& pts, const std::vector<std::uint8_t>& use, const ProfileOptions& o, const Axis* start) {
  o.Check();
  SHERD_CHECK_INPUT(pts.HasNormals(), "profile: the points need normals");
  SHERD_CHECK_INPUT(use.empty() || use.size() == pts.size(), "profile: one flag per point");
  AxisFit fit;
  const Lines l = Gather(pts, use, 40000);
  if (l.p.size() < 30) {
    fit.why = Cat("only ", l.p.size(), " points to fit an axis to");
    return fit;
  }
  std::vector<int> pick(l.p.size());
  for (std::size_t i = 0; i < pick.size(); ++i) pick[i] = int(i);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : l.p) centre += p;
  centre /= double(l.p.size());
  double scale = 0;
  for (const auto& p : l.p) scale += (p - centre).squaredNorm();
  scale = std::sqrt(scale / double(l.p.size()));
  double best = INFINITY, sigma = 0;
  if (start) {
    fit.axis = *start;
    sigma = Refine(l, pick, o.iterations, &fit.axis);
  } else {
    // Every start refined a little and scored with one scale (a thousandth of the size:
    // the Cauchy cost then counts the lines that meet the axis), the best refined fully.
    std::vector<Axis> starts = Starts(l, pick, centre, scale);
    for (const Axis& a : PatchStarts(l, 16)) starts.push_back(a);
    for (Axis ax : starts) {
      Refine(l, pick, 4, &ax);
      const double cost = Cost(l, pick, ax, 1e-3 * scale);
      if (cost < best) best = cost, fit.axis = ax;
    }
    sigma = Refine(l, pick, o.iterations, &fit.axis);
  }
  std::size_t in = 0;
  double sse = 0;
  for (const int i : pick) {
    const double e = Residual(fit.axis, l.p[i], l.n[i]);
    if (std::abs(e) < 3 * sigma) ++in, sse += e * e;
  }
  fit.rms_mm = std::sqrt(sse / double(std::max<std::size_t>(1, in)));
  fit.inlier_share = double(in) / double(pick.size());
  fit.weight.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double e = Residual(fit.axis, pts.positions[i].cast<double>(), pts.normals[i].cast<double>()) / (2.385 * sigma);
    fit.weight[i] = float(1 / (1 + e * e));
  }
  const double turn = TurnDeg(l, pick, fit.axis);
  fit.ok = turn >= o.min_turn_deg && fit.inlier_share > 0.3;
  if (!fit.ok)
    fit.why = Cat("the normals turn ", turn, " degrees about the best axis and ", 100 * fit.inlier_share,
                  " % of them meet it: no body of revolution");
  return fit;
}

}  // namespace sherd
