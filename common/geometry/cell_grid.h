// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Points binned in cubic cells: a sorted index, so each cell's points are contiguous, and
// a hash table of the occupied cells. Cheaper to build than a k-d tree (one parallel sort)
// and cache-friendly to sweep cell by cell, for the neighbourhood queries whose reach is
// known in advance.

#include <array>
#include <cstdint>
#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

class CellGrid {
 public:
  // Throws InputError if the cloud spans more than 2^21 cells along an axis.
  CellGrid(const std::vector<Eigen::Vector3f>& points, double side);

  double side() const { return side_; }
  std::size_t cells() const { return keys_.size(); }
  // The points of cell c: order()[begin(c)] .. order()[end(c) - 1].
  const std::vector<std::uint32_t>& order() const { return order_; }
  std::uint32_t begin(std::size_t c) const { return start_[c]; }
  std::uint32_t end(std::size_t c) const { return start_[c + 1]; }
  std::array<long, 3> Coords(std::size_t c) const;
  // The cell at integer coordinates, or -1 if it holds no point.
  long Find(long x, long y, long z) const;
  // The cell's lower corner.
  Eigen::Vector3d Corner(std::size_t c) const;

 private:
  static std::uint64_t Pack(long x, long y, long z);
  void BuildTable();
  std::size_t Slot(std::uint64_t key) const;
  double side_;
  Eigen::Vector3d origin_;
  std::vector<std::uint32_t> order_;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> start_;
  std::vector<std::uint32_t> table_;  // cell + 1 by hashed key; 0 is empty
  int shift_ = 60;
};

// The point of each occupied cell nearest the cell's centre, with its attributes: an even
// sample whose points are real measurements, not averages. A side <= 0 keeps every point.
PointCloud SampleOnePerCell(const PointCloud& cloud, double cell_mm);

}  // namespace sherd
