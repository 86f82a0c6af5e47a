// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/geometry/cell_grid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include "common/base/error.h"

namespace sherd {

std::uint64_t CellGrid::Pack(long x, long y, long z) {
  return (std::uint64_t(x) << 42) | (std::uint64_t(y) << 21) | std::uint64_t(z);
}

namespace {

// Least significant digit first, 11 bits a pass: stable, so equal keys keep the indices'
// order and the result is the same on every run. A view's 200 k points take three passes
// (~1 ms), where sorting (key, index) pairs took 8-12 ms, a third of the device's denoising.
void RadixSort(std::uint64_t largest, std::vector<std::uint64_t>* keys, std::vector<std::uint32_t>* index) {
  constexpr int kDigit = 11;
  constexpr std::size_t kBuckets = std::size_t(1) << kDigit;
  const std::size_t n = keys->size();
  std::vector<std::uint64_t> keys_out(n);
  std::vector<std::uint32_t> index_out(n);
  std::vector<std::size_t> count(kBuckets);
  for (int shift = 0; shift < 64 && (largest >> shift) != 0; shift += kDigit) {
    std::fill(count.begin(), count.end(), 0);
    for (std::uint64_t k : *keys) ++count[(k >> shift) & (kBuckets - 1)];
    std::size_t sum = 0;
    for (std::size_t& c : count) sum += std::exchange(c, sum);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t to = count[((*keys)[i] >> shift) & (kBuckets - 1)]++;
      keys_out[to] = (*keys)[i];
      index_out[to] = (*index)[i];
    }
    keys->swap(keys_out);
    index->swap(index_out);
  }
}

}  // namespace

CellGrid::CellGrid(const std::vector<Eigen::Vector3f>& p, double side) : side_(side) {
  SHERD_CHECK_INPUT(side > 0 && std::isfinite(side), "cell grid: cell side must be positive");
  const std::size_t n = p.size();
  SHERD_CHECK_INPUT(n < (std::size_t(1) << 32), "cell grid: too many points");
  BoundingBox box;
  for (const auto& q : p) box.Extend(q.cast<double>());
  origin_ = n ? box.min : Eigen::Vector3d::Zero();
  const Eigen::Vector3d extent = n ? Eigen::Vector3d((box.max - box.min) / side) : Eigen::Vector3d::Zero();
  SHERD_CHECK_INPUT(extent.maxCoeff() < double(1 << 21) - 1, "cell grid: cells of ", side,
                    " mm are too small for a cloud ", (box.max - box.min).maxCoeff(), " mm across");
  // Each point's cell as a dense key (x ny + y) nz + z, which orders cells as Pack does.
  const std::uint64_t ny = std::uint64_t(extent.y()) + 1, nz = std::uint64_t(extent.z()) + 1;
  const std::uint64_t largest = (std::uint64_t(extent.x()) * ny + ny - 1) * nz + nz - 1;
  std::vector<std::uint64_t> dense(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 8192), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const Eigen::Vector3d q = (p[i].cast<double>() - origin_) / side_;
      dense[i] = (std::uint64_t(q.x()) * ny + std::uint64_t(q.y())) * nz + std::uint64_t(q.z());
    }
  });
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0u);
  RadixSort(largest, &dense, &order_);
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0 || dense[i] != dense[i - 1]) {
      const std::uint64_t d = dense[i];
      keys_.push_back(Pack(long(d / nz / ny), long(d / nz % ny), long(d % nz)));
      start_.push_back(std::uint32_t(i));
    }
  }
  start_.push_back(std::uint32_t(n));
  BuildTable();
}

// Open addressing at a load of at most one half: a lookup is about one probe, where a
// binary search over the sorted keys took ~log2(cells) cache misses.
void CellGrid::BuildTable() {
  int bits = 4;
  while ((std::size_t(1) << bits) < 2 * keys_.size()) ++bits;
  shift_ = 64 - bits;
  table_.assign(std::size_t(1) << bits, 0);
  const std::size_t mask = table_.size() - 1;
  for (std::size_t c = 0; c < keys_.size(); ++c) {
    std::size_t h = Slot(keys_[c]);
    while (table_[h]) h = (h + 1) & mask;
    table_[h] = std::uint32_t(c + 1);
  }
}

std::size_t CellGrid::Slot(std::uint64_t key) const { return std::size_t((key * 0x9E3779B97F4A7C15ull) >> shift_); }

std::array<long, 3> CellGrid::Coords(std::size_t c) const {
  const std::uint64_t k = keys_[c];
  return {long(k >> 42), long((k >> 21) & 0x1FFFFF), long(k & 0x1FFFFF)};
}

long CellGrid::Find(long x, long y, long z) const {
  if (x < 0 || y < 0 || z < 0 || x >= (1 << 21) || y >= (1 << 21) || z >= (1 << 21)) return -1;
  const std::uint64_t k = Pack(x, y, z);
  const std::size_t mask = table_.size() - 1;
  for (std::size_t h = Slot(k);; h = (h + 1) & mask) {
    const std::uint32_t c = table_[h];
    if (c == 0) return -1;
    if (keys_[c - 1] == k) return long(c - 1);
  }
}

Eigen::Vector3d CellGrid::Corner(std::size_t c) const {
  const auto xyz = Coords(c);
  return origin_ + side_ * Eigen::Vector3d(double(xyz[0]), double(xyz[1]), double(xyz[2]));
}

PointCloud SampleOnePerCell(const PointCloud& cloud, double cell_mm) {
  if (cell_mm <= 0 || cloud.empty()) return cloud;
  const CellGrid grid(cloud.positions, cell_mm);
  PointCloud out;
  for (std::size_t c = 0; c < grid.cells(); ++c) {
    const Eigen::Vector3d centre = grid.Corner(c) + Eigen::Vector3d::Constant(0.5 * cell_mm);
    std::uint32_t best = grid.order()[grid.begin(c)];
    double best_d = 1e300;
    for (std::uint32_t k = grid.begin(c); k < grid.end(c); ++k) {
      const std::uint32_t p = grid.order()[k];
      const double d = (cloud.positions[p].cast<double>() - centre).squaredNorm();
      if (d < best_d) best_d = d, best = p;
    }
    out.positions.push_back(cloud.positions[best]);
    if (cloud.HasNormals()) out.normals.push_back(cloud.normals[best]);
    if (cloud.HasColors()) out.colors.push_back(cloud.colors[best]);
    if (cloud.HasQuality()) out.quality.push_back(cloud.quality[best]);
  }
  return out;
}

}  // namespace sherd
