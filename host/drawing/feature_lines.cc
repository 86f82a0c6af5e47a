// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/drawing/feature_lines.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>

#include "common/base/error.h"

namespace sherd {

void FeatureLineOptions::Check() const {
  SHERD_CHECK_INPUT(radius >= 1.5 && radius <= 20, "feature lines: radius must be 1.5..20 spacings (got ", radius, ")");
  SHERD_CHECK_INPUT(context > radius, "feature lines: context (", context, ") must exceed the radius (", radius, ")");
  SHERD_CHECK_INPUT(link >= 1 && min_length >= 0, "feature lines: link must be >= 1 spacing, min_length >= 0");
  SHERD_CHECK_INPUT(min_turn_deg > 0 && min_turn_deg < 90, "feature lines: min_turn_deg must be in (0, 90)");
  SHERD_CHECK_INPUT(noise_factor >= 0, "feature lines: noise_factor must be >= 0");
}

const char* ToString(LineKind kind) {
  switch (kind) {
    case LineKind::kRidge: return "ridge";
    case LineKind::kValley: return "valley";
    case LineKind::kBreak: return "break";
  }
  return "?";
}

double FeatureLine::Length() const {
  double l = 0;
  for (std::size_t i = 1; i < points.size(); ++i) l += (points[i] - points[i - 1]).norm();
  return l;
}

namespace {

struct Fit {
  float kmax = 0, kmin = 0, residual = 0;
  Eigen::Vector3f dmax = Eigen::Vector3f::Zero(), dmin = Eigen::Vector3f::Zero();
};

// z = a x^2 + b xy + c y^2 + d x + e y + f in point i's tangent frame (z outward): the
// second fundamental form is -[2a b; b 2c] (convex outward positive), its eigenvectors the
// principal directions. Neighbours facing away (across a crease sharper than 53 degrees, or
// through a thin wall) are left out, so a wall's other skin does not bend the fit.
Fit FitQuadric(const PointCloud& s, std::size_t i, const std::vector<std::uint32_t>& nb) {
  Fit out;
  const Eigen::Vector3d p = s.positions[i].cast<double>();
  const Eigen::Vector3d n = s.normals[i].cast<double>().normalized();
  const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
  Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> atb = Eigen::Matrix<double, 6, 1>::Zero();
  double ztz = 0;
  int used = 0;
  for (const std::uint32_t j : nb) {
    if (s.normals[j].dot(s.normals[i]) <= 0.6f) continue;
    const Eigen::Vector3d d = s.positions[j].cast<double>() - p;
    const double x = d.dot(u), y = d.dot(v), z = d.dot(n);
    Eigen::Matrix<double, 6, 1> row;
    row << x * x, x * y, y * y, x, y, 1;
    ata.selfadjointView<Eigen::Lower>().rankUpdate(row);
    atb += row * z;
    ztz += z * z;
    ++used;
  }
  if (used < 10) return out;
  ata = ata.selfadjointView<Eigen::Lower>();
  const Eigen::Matrix<double, 6, 1> q =
      (ata + 1e-9 * ata.trace() * Eigen::Matrix<double, 6, 6>::Identity()).ldlt().solve(atb);
  Eigen::Matrix2d h;
  h << -2 * q[0], -q[1], -q[1], -2 * q[2];
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(h);
  out.kmin = float(eig.eigenvalues()[0]);
  out.kmax = float(eig.eigenvalues()[1]);
  const Eigen::Vector2d e0 = eig.eigenvectors().col(0), e1 = eig.eigenvectors().col(1);
  out.dmin = (e0.x() * u + e0.y() * v).cast<float>();
  out.dmax = (e1.x() * u + e1.y() * v).cast<float>();
  out.residual = float(std::sqrt(std::max(0.0, ztz - 2 * q.dot(atb) + q.dot(ata * q)) / used));
  return out;
}

float Median(std::vector<float>* v) {
  if (v->empty()) return 0;
  auto mid = v->begin() + std::ptrdiff_t(v->size() / 2);
  std::nth_element(v->begin(), mid, v->end());
  return *mid;
}

// The strength of each point's curvature over the median of its surroundings': ridge from
// kmax, valley from -kmin. Every fourth neighbour is enough for a median.
void Strengths(const PointCloud& s, const KnnIndex& index, const Curvatures& c, float context_mm,
               std::vector<float>* ridge, std::vector<float>* valley) {
  ridge->assign(s.size(), 0);
  valley->assign(s.size(), 0);
  tbb::parallel_for(std::size_t(0), s.size(), [&](std::size_t i) {
    std::vector<std::uint32_t> nb;
    std::vector<float> d2, hi, lo;
    index.Radius(s.positions[i], context_mm, &nb, &d2, false);
    for (std::size_t k = 0; k < nb.size(); k += 4) {
      if (s.normals[nb[k]].dot(s.normals[i]) <= 0.6f) continue;
      hi.push_back(c.kmax[nb[k]]);
      lo.push_back(c.kmin[nb[k]]);
    }
    (*ridge)[i] = c.kmax[i] - Median(&hi);
    (*valley)[i] = Median(&lo) - c.kmin[i];
  });
}

// The strength the surface's noise gives: a robust sigma (1.4826 MAD) over all points,
// most of which lie on no feature.
double NoiseStrength(const std::vector<float>& strength) {
  std::vector<float> a(strength.size());
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = std::abs(strength[i]);
  return 1.4826 * Median(&a);
}

// Canny's non-maximum suppression across the line, then hysteresis: points of at least half
// the threshold that are maxima across the line, joined (within `link_mm`) to one of at
// least the threshold.
std::vector<std::uint8_t> LinePoints(const PointCloud& s, const KnnIndex& index, const std::vector<float>& strength,
                                     const std::vector<Eigen::Vector3f>& across, float threshold, float spacing,
                                     float link_mm) {
  const std::size_t n = s.size();
  std::vector<std::uint8_t> keep(n, 0);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    if (strength[i] < 0.5f * threshold) return;
    std::vector<std::uint32_t> nb;
    std::vector<float> d2;
    index.Radius(s.positions[i], 2 * spacing, &nb, &d2, false);
    for (std::size_t k = 0; k < nb.size(); ++k) {
      const Eigen::Vector3f d = s.positions[nb[k]] - s.positions[i];
      if (d2[k] > 0 && std::abs(d.dot(across[i])) > 0.7f * std::sqrt(d2[k]) && strength[nb[k]] > strength[i]) return;
    }
    keep[i] = 1;
  });
  std::vector<std::uint8_t> out(n, 0);
  std::deque<std::size_t> queue;
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i] && strength[i] >= threshold) out[i] = 1, queue.push_back(i);
  std::vector<std::uint32_t> nb;
  std::vector<float> d2;
  while (!queue.empty()) {
    const std::size_t i = queue.front();
    queue.pop_front();
    index.Radius(s.positions[i], link_mm, &nb, &d2, false);
    for (const std::uint32_t j : nb)
      if (keep[j] && !out[j]) out[j] = 1, queue.push_back(j);
  }
  return out;
}

std::vector<Eigen::Vector3f> Smoothed(std::vector<Eigen::Vector3f> line) {
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Eigen::Vector3f> next = line;
    for (std::size_t i = 1; i + 1 < line.size(); ++i) next[i] = 0.25f * line[i - 1] + 0.5f * line[i] + 0.25f * line[i + 1];
    line.swap(next);
  }
  return line;
}

void AddLines(const PointCloud& s, const std::vector<std::uint8_t>& flag, const std::vector<float>& strength,
              LineKind kind, double link_mm, double min_length_mm, std::vector<FeatureLine>* out) {
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> str;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (flag[i]) pts.push_back(s.positions[i]), str.push_back(strength[i]);
  if (pts.empty()) return;
  const KnnIndex index(pts);
  for (auto& path : LinkPoints(pts, link_mm, min_length_mm)) {
    FeatureLine line;
    line.kind = kind;
    std::vector<float> along;
    for (const auto& p : path) along.push_back(str[index.Nearest(p)]);
    line.strength = Median(&along);
    line.points = Smoothed(std::move(path));
    out->push_back(std::move(line));
  }
}

}  // namespace

Curvatures PrincipalCurvatures(const PointCloud& s, const KnnIndex& index, double radius_mm) {
  SHERD_CHECK_INPUT(s.HasNormals(), "principal curvatures need normals");
  Curvatures c;
  const std::size_t n = s.size();
  c.kmax.resize(n), c.kmin.resize(n), c.dmax.resize(n), c.dmin.resize(n), c.residual.resize(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    std::vector<std::uint32_t> nb;
    std::vector<float> d2;
    index.Radius(s.positions[i], float(radius_mm), &nb, &d2, false);
    const Fit f = FitQuadric(s, i, nb);
    c.kmax[i] = f.kmax, c.kmin[i] = f.kmin, c.dmax[i] = f.dmax, c.dmin[i] = f.dmin, c.residual[i] = f.residual;
  });
  return c;
}

FeatureLineResult FindFeatureLines(const PointCloud& s, double spacing, const FeatureLineOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(spacing > 0, "feature lines: the spacing must be positive");
  FeatureLineResult r;
  if (s.size() < 20) return r;
  const KnnIndex index(s.positions);
  const double radius_mm = o.radius * spacing;
  r.curvatures = PrincipalCurvatures(s, index, radius_mm);
  Strengths(s, index, r.curvatures, float(o.context * spacing), &r.ridge_strength, &r.valley_strength);
  const double noise = std::max(NoiseStrength(r.ridge_strength), NoiseStrength(r.valley_strength));
  r.threshold = std::max(o.min_turn_deg * M_PI / 180 / radius_mm, o.noise_factor * noise);
  const float link_mm = float(o.link * spacing);
  const auto& c = r.curvatures;
  if (o.ridges) {
    const auto flag = LinePoints(s, index, r.ridge_strength, c.dmax, float(r.threshold), float(spacing), link_mm);
    AddLines(s, flag, r.ridge_strength, LineKind::kRidge, link_mm, o.min_length * spacing, &r.lines);
  }
  if (o.valleys) {
    const auto flag = LinePoints(s, index, r.valley_strength, c.dmin, float(r.threshold), float(spacing), link_mm);
    AddLines(s, flag, r.valley_strength, LineKind::kValley, link_mm, o.min_length * spacing, &r.lines);
  }
  return r;
}

}  // namespace sherd
