// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/geometry/cell_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "common/base/error.h"

namespace sherd {
namespace {

TEST(CellGrid, EveryPointIsInItsCellOnce) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-5, 5);
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < 5000; ++i) p.emplace_back(u(rng), u(rng), 0.2f * u(rng));
  const CellGrid g(p, 0.7);
  std::vector<int> seen(p.size(), 0);
  for (std::size_t c = 0; c < g.cells(); ++c) {
    ASSERT_LT(g.begin(c), g.end(c));
    const Eigen::Vector3d lo = g.Corner(c);
    const auto xyz = g.Coords(c);
    EXPECT_EQ(g.Find(xyz[0], xyz[1], xyz[2]), long(c));
    for (std::uint32_t i = g.begin(c); i < g.end(c); ++i) {
      const Eigen::Vector3d q = p[g.order()[i]].cast<double>() - lo;
      EXPECT_GE(q.minCoeff(), -1e-6);
      EXPECT_LT(q.maxCoeff(), 0.7 + 1e-6);
      ++seen[g.order()[i]];
    }
  }
  for (int s : seen) EXPECT_EQ(s, 1);
  // Every coordinate in and around the cloud: found exactly where a cell is occupied.
  std::set<std::array<long, 3>> occupied;
  for (std::size_t c = 0; c < g.cells(); ++c) occupied.insert(g.Coords(c));
  int empty = 0;
  for (long x = -1; x <= 16; ++x)
    for (long y = -1; y <= 16; ++y)
      for (long z = -1; z <= 4; ++z) {
        const long c = g.Find(x, y, z);
        ASSERT_EQ(c >= 0, occupied.count({x, y, z}) == 1) << x << " " << y << " " << z;
        if (c >= 0) {
          EXPECT_EQ(g.Coords(std::size_t(c)), (std::array<long, 3>{x, y, z}));
        }
        empty += c < 0;
      }
  EXPECT_GT(empty, 100);
  EXPECT_EQ(g.Find(-1, 0, 0), -1);
  EXPECT_EQ(g.Find(100000, 0, 0), -1);
}

// Cells in (x, y, z) order and each cell's points in their own order, whatever the grid's
// span: a few cells, or a million along each axis (every digit of the sort in use).
TEST(CellGrid, CellsInOrderAndPointsInTheirs) {
  for (const double span : {3.0, 400.0, 1e6}) {
    std::mt19937 rng(static_cast<unsigned>(span));
    std::uniform_real_distribution<float> u(0, float(span));
    std::vector<Eigen::Vector3f> p;
    for (int i = 0; i < 20000; ++i) p.emplace_back(u(rng), u(rng), u(rng));
    for (int i = 0; i < 2000; ++i) p.push_back(p[std::size_t(rng() % p.size())]);  // shared cells
    const CellGrid g(p, 1.0);
    std::vector<int> seen(p.size(), 0);
    for (std::size_t c = 0; c < g.cells(); ++c) {
      if (c > 0) {
        EXPECT_LT(g.Coords(c - 1), g.Coords(c)) << "span " << span;
      }
      for (std::uint32_t i = g.begin(c); i < g.end(c); ++i) {
        ++seen[g.order()[i]];
        if (i > g.begin(c)) {
          EXPECT_LT(g.order()[i - 1], g.order()[i]) << "span " << span;
        }
      }
    }
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), long(p.size()));
    EXPECT_LT(g.cells(), p.size());
  }
}

TEST(CellGrid, RejectsCellsTooSmallForTheCloud) {
  const std::vector<Eigen::Vector3f> p = {{0, 0, 0}, {1000, 0, 0}};
  EXPECT_THROW(CellGrid(p, 1e-4), InputError);
  EXPECT_THROW(CellGrid(p, 0), InputError);
  EXPECT_EQ(CellGrid({}, 1.0).cells(), 0u);
}

}  // namespace
}  // namespace sherd
