// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/filters/denoise.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <numeric>
#include <tuple>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"
#include "common/geometry/knn.h"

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
  const KnnIndex index(c.positions, 32);  // larger leaves: a faster build, as fast a k = 16 query
  std::vector<float> mean_d(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint32_t> idx;
    std::vector<float> d2;
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      index.Knn(c.positions[i], o.k + 1, &idx, &d2);
      double s = 0;
      int m = 0;
      for (std::size_t j = 0; j < idx.size() && m < o.k; ++j)  // all but the point itself
        if (idx[j] != i) s += std::sqrt(d2[j]), ++m;
      mean_d[i] = float(s / std::max(1, m));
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
    // A child of the root needs no halving, and a compare-exchange takes the cache line
    // even when it changes nothing: both threads would fight over the root's neighbours.
    if (g == p) return p;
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

// Components of the graph "closer than r" without a radius search per point: points are
// binned in cubic cells of side r / sqrt(3), so the points of one cell are all within r of
// each other and join at once; two cells join as soon as one pair of their points is
// within r, found with an early exit. Dense surfaces make that first pair the first one
// tried, so the work is ~ cells x neighbour cells, not points x neighbours.
std::vector<std::uint8_t> ComponentKeep(const PointCloud& c, const ComponentOptions& o) {
  o.Check();
  const std::size_t n = c.size();
  std::vector<std::uint8_t> keep(n, 1);
  if (n == 0) return keep;
  const double side = o.radius_mm / std::sqrt(3.0) * (1 - 1e-9);  // a cell's diagonal is within r
  const CellGrid grid(c.positions, side);
  const auto& order = grid.order();
  const std::size_t cells = grid.cells();
  // Neighbour offsets (half of them: each pair of cells is tried once) whose closest
  // approach is within r: the cells that touch, and those a cell apart.
  std::vector<std::array<int, 3>> touching, apart;
  const double reach = o.radius_mm / side;
  for (int dx = -2; dx <= 2; ++dx)
    for (int dy = -2; dy <= 2; ++dy)
      for (int dz = -2; dz <= 2; ++dz) {
        if (std::make_tuple(dx, dy, dz) <= std::make_tuple(0, 0, 0)) continue;
        const double gx = std::max(0, std::abs(dx) - 1), gy = std::max(0, std::abs(dy) - 1),
                     gz = std::max(0, std::abs(dz) - 1);
        const double gap2 = gx * gx + gy * gy + gz * gz;
        if (gap2 <= reach * reach) (gap2 == 0 ? touching : apart).push_back({dx, dy, dz});
      }
  std::vector<std::atomic<std::uint32_t>> parent(cells);
  for (std::size_t i = 0; i < cells; ++i) parent[i].store(std::uint32_t(i));
  const float r2 = float(o.radius_mm * o.radius_mm);
  auto join = [&](const std::vector<std::array<int, 3>>& offsets) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells, 1024), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t a = range.begin(); a < range.end(); ++a) {
        const auto xyz = grid.Coords(a);
        for (const auto& off : offsets) {
          const long b = grid.Find(xyz[0] + off[0], xyz[1] + off[1], xyz[2] + off[2]);
          if (b < 0 || Find(parent, std::uint32_t(a)) == Find(parent, std::uint32_t(b))) continue;
          bool joined = false;
          for (std::uint32_t i = grid.begin(a); i < grid.end(a) && !joined; ++i)
            for (std::uint32_t j = grid.begin(b); j < grid.end(b); ++j)
              if ((c.positions[order[i]] - c.positions[order[j]]).squaredNorm() <= r2) {
                joined = true;
                break;
              }
          if (joined) Unite(parent, std::uint32_t(a), std::uint32_t(b));
        }
      }
    });
  };
  // Touching cells first: on a surface they join nearly everything, so the cells a cell
  // apart (whose pairs are mostly beyond r, every one of them tried) are then mostly found
  // joined already. The components do not depend on the order; the time halves.
  join(touching);
  join(apart);
  std::vector<std::uint32_t> size(cells, 0);
  for (std::size_t a = 0; a < cells; ++a) size[Find(parent, std::uint32_t(a))] += grid.end(a) - grid.begin(a);
  for (std::size_t a = 0; a < cells; ++a) {
    const bool big = size[Find(parent, std::uint32_t(a))] >= std::uint32_t(o.min_size);
    for (std::uint32_t i = grid.begin(a); i < grid.end(a); ++i) keep[order[i]] = big;
  }
  return keep;
}

// In blocks: each block's survivors are counted, then copied to their place, both in
// parallel (a view's cloud is selected twice per view on the device).
PointCloud Select(const PointCloud& c, const std::vector<std::uint8_t>& keep) {
  SHERD_CHECK_INPUT(keep.size() == c.size(), "mask has ", keep.size(), " entries for ", c.size(), " points");
  constexpr std::size_t kBlock = 16384;
  const std::size_t blocks = (c.size() + kBlock - 1) / kBlock;
  std::vector<std::size_t> first(blocks + 1, 0);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    const auto begin = keep.begin() + std::ptrdiff_t(b * kBlock);
    const auto end = keep.begin() + std::ptrdiff_t(std::min(c.size(), (b + 1) * kBlock));
    first[b + 1] = std::size_t(std::count_if(begin, end, [](std::uint8_t k) { return k != 0; }));
  });
  for (std::size_t b = 0; b < blocks; ++b) first[b + 1] += first[b];
  PointCloud out;
  out.positions.resize(first[blocks]);
  if (c.HasNormals()) out.normals.resize(first[blocks]);
  if (c.HasColors()) out.colors.resize(first[blocks]);
  if (c.HasQuality()) out.quality.resize(first[blocks]);
  tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
    std::size_t o = first[b];
    for (std::size_t i = b * kBlock; i < std::min(c.size(), (b + 1) * kBlock); ++i) {
      if (!keep[i]) continue;
      out.positions[o] = c.positions[i];
      if (c.HasNormals()) out.normals[o] = c.normals[i];
      if (c.HasColors()) out.colors[o] = c.colors[i];
      if (c.HasQuality()) out.quality[o] = c.quality[i];
      ++o;
    }
  });
  return out;
}

}  // namespace sherd
