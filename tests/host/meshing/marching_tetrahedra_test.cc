// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/meshing/marching_tetrahedra.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <tuple>

#include "common/base/error.h"
#include "common/sim/builtin_objects.h"
#include "tests/host/meshing/mesh_checks.h"

namespace sherd {
namespace {

VoxelField Grid(int n, double step, const Eigen::Vector3d& origin) {
  VoxelField f;
  f.step = step;
  f.nx = f.ny = f.nz = n;
  f.origin = origin;
  f.values.resize(std::size_t(n) * std::size_t(n) * std::size_t(n));
  return f;
}

TEST(MarchingTetrahedra, ASphereIsClosedOutwardAndOnItsSurface) {
  const double r = 10, step = 0.5;
  const int n = int(std::ceil(2 * (r + 3 * step) / step)) + 1;
  VoxelField f = Grid(n, step, Eigen::Vector3d::Constant(-(r + 3 * step)));
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) f.values[f.Index(i, j, k)] = float(f.Position(i, j, k).norm() - r);
  const TriangleMesh m = MarchingTetrahedra(f);
  EXPECT_TRUE(sherd::testing::Watertight(m));
  double worst = 0;
  for (const auto& v : m.vertices) worst = std::max(worst, std::abs(double(v.norm()) - r));
  EXPECT_LT(worst, 0.02);  // linear interpolation on edges at most 0.87 steps long
  const double volume = SignedVolume(m), truth = 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(volume, truth, 0.01 * truth);  // positive: the triangles face outward
}

// Noise is every ambiguous case at once: saddles on faces and inside cells, cells touching
// at an edge or a corner, samples exactly zero. The mesh must still be closed and manifold.
TEST(MarchingTetrahedra, NoiseGivesAClosedManifoldMesh) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> level(-2, 2);
  const int n = 24;
  VoxelField f = Grid(n, 1, Eigen::Vector3d::Zero());
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const bool border = i == 0 || j == 0 || k == 0 || i == n - 1 || j == n - 1 || k == n - 1;
        f.values[f.Index(i, j, k)] = border ? 1.0f : float(level(rng));
      }
  const TriangleMesh m = MarchingTetrahedra(f);
  ASSERT_GT(m.triangles.size(), 10000u);
  EXPECT_TRUE(sherd::testing::Watertight(m));
  EXPECT_GT(SignedVolume(m), 0);
  // Samples exactly zero must not put two vertices at one place (STL would merge them).
  std::set<std::tuple<float, float, float>> at;
  for (const auto& v : m.vertices) at.insert({v.x(), v.y(), v.z()});
  EXPECT_EQ(at.size(), m.vertices.size());
}

TEST(MarchingTetrahedra, BadGridsAreRefused) {
  VoxelField f;
  f.nx = f.ny = f.nz = 1;
  f.values = {1.0f};
  EXPECT_THROW(MarchingTetrahedra(f), InputError);
  f.nx = f.ny = f.nz = 3;
  EXPECT_THROW(MarchingTetrahedra(f), InputError);
}

}  // namespace
}  // namespace sherd
