// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/denoise.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <atomic>
#include <cmath>
#include <numeric>

#include "common/error.h"
#include "common/knn.h"

namespace sherd {

void StatisticalOptions::Check() const {
  SHERD_CHECK_INPUT(k >= 1 && k <= 1000, "statistical outlier removal: k must be 1..1000");
  SHERD_CHECK_INPUT(std_ratio > 0, "statistical outlier removal: std ratio must be positive");
}
void RadiusOptions::Check() const {
  SHERD_CHECK_INPUT(radius_mm > 0, "radius outlier removal: radius must be positive");
  SHERD_CHECK_INPUT(min_neighbors >= 1, "radius outlier removal: min neighbours must be >= 1");
}
void ComponentOptions::Check() const {
  SHERD_CHECK_INPUT(radius_mm > 0, "component removal: radius must be positive");
  SHERD_CHECK_INPUT(min_size >= 1, "component removal: min size must be >= 1");
}

std::vector<std::uint8_t> StatisticalKeep(const PointCloud& c, const StatisticalOptions& o) {
  o.Check();
  const std::size_t n = c.size();
  std::vector<std::uint8_t> keep(n, 1);
  if (n <= std::size_t(o.k)) return keep;
  const KnnIndex index(c.positions);
  std::vector<float> mean_d(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint32_t> idx;
    std::vector<float> d2;
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      index.Knn(c.positions[i], o.k + 1, &idx, &d2);  // the first is the point itself
      double s = 0;
      for (std::size_t j = 1; j < d2.size(); ++j) s += std::sqrt(d2[j]);
      mean_d[i] = float(s / double(d2.size() - 1));
    }
  });
  double sum = 0, sum2 = 0;
  for (float d : mean_d) {
    sum += d;
    sum2 += double(d) * d;
  }
  const double mu = sum / n, sigma = std::sqrt(std::max(0.0, sum2 / n - mu * mu));
  const double limit = mu + o.std_ratio * sigma;
  for (std::size_t i = 0; i < n; ++i) keep[i] = mean_d[i] <= limit;
  return keep;
}

std::vector<std::uint8_t> RadiusKeep(const PointCloud& c, const RadiusOptions& o) {
  o.Check();
  const std::size_t n = c.size();
  std::vector<std::uint8_t> keep(n, 0);
  if (n == 0) return keep;
  const KnnIndex index(c.positions);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint32_t> idx;
    std::vector<float> d2;
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      // The k nearest suffice: min_neighbors + 1 within the radius (the point itself first).
      index.Knn(c.positions[i], o.min_neighbors + 1, &idx, &d2);
      keep[i] = d2.size() == std::size_t(o.min_neighbors + 1) && d2.back() <= float(o.radius_mm * o.radius_mm);
    }
  });
  return keep;
}

namespace {

// Union-find with path halving; the lower index becomes the root, which keeps it
// deterministic whatever the order of the unions.
std::uint32_t Find(std::vector<std::atomic<std::uint32_t>>& parent, std::uint32_t i) {
  while (true) {
    std::uint32_t p = parent[i].load(std::memory_order_relaxed);
    if (p == i) return i;
    const std::uint32_t g = parent[p].load(std::memory_order_relaxed);
    parent[i].compare_exchange_weak(p, g, std::memory_order_relaxed);
    i = g;
  }
}

void Unite(std::vector<std::atomic<std::uint32_t>>& parent, std::uint32_t a, std::uint32_t b) {
  while (true) {
    a = Find(parent, a);
    b = Find(parent, b);
    if (a == b) return;
    if (a > b) std::swap(a, b);
    std::uint32_t expected = b;
    if (parent[b].compare_exchange_strong(expected, a)) return;
  }
}

}  // namespace

std::vector<std::uint8_t> ComponentKeep(const PointCloud& c, const ComponentOptions& o) {
  o.Check();
  const std::size_t n = c.size();
  std::vector<std::uint8_t> keep(n, 1);
  if (n == 0) return keep;
  const KnnIndex index(c.positions);
  std::vector<std::atomic<std::uint32_t>> parent(n);
  for (std::size_t i = 0; i < n; ++i) parent[i].store(std::uint32_t(i));
  const float r = float(o.radius_mm);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    std::vector<std::uint32_t> idx;
    std::vector<float> d2;
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      index.Radius(c.positions[i], r, &idx, &d2);
      for (std::uint32_t j : idx)
        if (j > i) Unite(parent, std::uint32_t(i), j);
    }
  });
  std::vector<std::uint32_t> size(n, 0), root(n);
  for (std::size_t i = 0; i < n; ++i) ++size[root[i] = Find(parent, std::uint32_t(i))];
  for (std::size_t i = 0; i < n; ++i) keep[i] = size[root[i]] >= std::uint32_t(o.min_size);
  return keep;
}

PointCloud Select(const PointCloud& c, const std::vector<std::uint8_t>& keep) {
  SHERD_CHECK_INPUT(keep.size() == c.size(), "mask has ", keep.size(), " entries for ", c.size(), " points");
  PointCloud out;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!keep[i]) continue;
    out.positions.push_back(c.positions[i]);
    if (c.HasNormals()) out.normals.push_back(c.normals[i]);
    if (c.HasColors()) out.colors.push_back(c.colors[i]);
    if (c.HasQuality()) out.quality.push_back(c.quality[i]);
  }
  return out;
}

}  // namespace sherd
