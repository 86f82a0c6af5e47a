// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/exposure.h"

#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>

#include "common/base/error.h"
#include "common/geometry/knn.h"

namespace sherd {

void ExposureOptions::Check() const {
  SHERD_CHECK_INPUT(max_distance_mm > 0 && min_normal_cos > -1 && min_normal_cos <= 1,
                    "exposure: distance must be positive and the normal cosine in (-1, 1]");
  SHERD_CHECK_INPUT(samples > 0 && min_pairs > 0, "exposure: samples and min_pairs must be positive");
  SHERD_CHECK_INPUT(min_level >= 0 && max_level > min_level && max_level <= 255, "exposure: levels out of order");
}

namespace {

struct PairRatio {
  int a = 0, b = 0, count = 0;
  double log_ratio = 0;  // median log(colour in a / colour in b)
};

double Grey(const Rgb& c) { return (double(c[0]) + c[1] + c[2]) / 3; }

// The median log ratio of a's colours to b's over a's sampled points that b saw too.
PairRatio MeasurePair(const PointCloud& a, const PointCloud& b, const KnnIndex& b_index, int ia, int ib,
                      const ExposureOptions& o) {
  PairRatio r{ia, ib, 0, 0};
  std::vector<double> logs;
  const std::size_t step = std::max<std::size_t>(1, a.size() / std::size_t(o.samples));
  const float max_d2 = float(o.max_distance_mm * o.max_distance_mm);
  for (std::size_t i = 0; i < a.size(); i += step) {
    std::uint32_t j;
    float d2;
    if (!b_index.NearestWithin(a.positions[i], max_d2, &j, &d2)) continue;
    if (a.normals[i].dot(b.normals[j]) < o.min_normal_cos) continue;
    const double ga = Grey(a.colors[i]), gb = Grey(b.colors[j]);
    if (std::min(ga, gb) < o.min_level || std::max(ga, gb) > o.max_level) continue;
    logs.push_back(std::log(ga / gb));
  }
  r.count = int(logs.size());
  if (r.count < o.min_pairs) return r;
  std::nth_element(logs.begin(), logs.begin() + std::ptrdiff_t(logs.size() / 2), logs.end());
  r.log_ratio = logs[logs.size() / 2];
  return r;
}

bool Overlap(const BoundingBox& a, const BoundingBox& b, double margin) {
  for (int k = 0; k < 3; ++k)
    if (a.min[k] > b.max[k] + margin || b.min[k] > a.max[k] + margin) return false;
  return true;
}

std::vector<PairRatio> MeasurePairs(const std::vector<PointCloud>& views, const std::vector<int>& coloured,
                                    const ExposureOptions& o) {
  const std::size_t n = coloured.size();
  std::vector<std::unique_ptr<KnnIndex>> index(n);
  std::vector<BoundingBox> box(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t k) {
    index[k] = std::make_unique<KnnIndex>(views[std::size_t(coloured[k])].positions);
    box[k] = views[std::size_t(coloured[k])].Bounds();
  });
  std::vector<std::pair<std::size_t, std::size_t>> todo;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if (Overlap(box[i], box[j], o.max_distance_mm)) todo.emplace_back(i, j);
  std::vector<PairRatio> ratios(todo.size());
  tbb::parallel_for(std::size_t(0), todo.size(), [&](std::size_t t) {
    const auto [i, j] = todo[t];
    ratios[t] = MeasurePair(views[std::size_t(coloured[i])], views[std::size_t(coloured[j])], *index[j], int(i),
                            int(j), o);
  });
  std::erase_if(ratios, [&](const PairRatio& r) { return r.count < o.min_pairs; });
  return ratios;
}

// Least squares over the pairs, x_a - x_b = log ratio weighted by sqrt(count); the mean of
// x held at 0, and a faint pull of every x to 0 fixing views no pair reaches.
Eigen::VectorXd SolveLogGains(const std::vector<PairRatio>& ratios, std::size_t n) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(Eigen::Index(n), Eigen::Index(n)) * 1e-6;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(Eigen::Index(n));
  A.array() += 1.0;  // (sum x)^2: the mean at 0
  for (const PairRatio& r : ratios) {
    const double w = std::sqrt(double(r.count));
    A(r.a, r.a) += w, A(r.b, r.b) += w, A(r.a, r.b) -= w, A(r.b, r.a) -= w;
    rhs(r.a) += w * r.log_ratio, rhs(r.b) -= w * r.log_ratio;
  }
  return A.ldlt().solve(rhs);
}

Rgb Scaled(const Rgb& c, double g) {
  Rgb out;
  for (std::size_t k = 0; k < 3; ++k) out[k] = std::uint8_t(std::lround(std::clamp(c[k] * g, 0.0, 255.0)));
  return out;
}

}  // namespace

ExposureResult NormaliseExposure(std::vector<PointCloud>* views, const ExposureOptions& o) {
  o.Check();
  ExposureResult result;
  result.gain.assign(views->size(), 1.0);
  std::vector<int> coloured;
  for (std::size_t k = 0; k < views->size(); ++k) {
    const PointCloud& v = (*views)[k];
    if (v.HasColors() && !v.empty()) {
      SHERD_CHECK_INPUT(v.HasNormals(), "exposure: view ", k, " has no normals");
      coloured.push_back(int(k));
    }
  }
  if (coloured.size() < 2) return result;
  const std::vector<PairRatio> ratios = MeasurePairs(*views, coloured, o);
  result.view_pairs = int(ratios.size());
  if (ratios.empty()) return result;
  const Eigen::VectorXd x = SolveLogGains(ratios, coloured.size());
  double sq = 0;
  for (const PairRatio& r : ratios) sq += std::pow(x(r.a) - x(r.b) - r.log_ratio, 2);
  result.residual = std::sqrt(sq / double(ratios.size()));
  for (std::size_t k = 0; k < coloured.size(); ++k) {
    PointCloud& v = (*views)[std::size_t(coloured[k])];
    const double g = std::exp(-x(Eigen::Index(k)));
    result.gain[std::size_t(coloured[k])] = g;
    tbb::parallel_for(std::size_t(0), v.size(), [&](std::size_t i) { v.colors[i] = Scaled(v.colors[i], g); });
  }
  return result;
}

}  // namespace sherd
