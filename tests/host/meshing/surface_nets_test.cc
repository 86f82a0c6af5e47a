// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/meshing/surface_nets.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/base/error.h"
#include "common/sim/builtin_objects.h"
#include "tests/host/meshing/mesh_checks.h"

namespace sherd {
namespace {

VoxelField Sphere(double radius, double step) {
  VoxelField f;
  f.step = step;
  const int n = int(std::ceil(2 * (radius + 3 * step) / step)) + 1;
  f.nx = f.ny = f.nz = n;
  f.origin = Eigen::Vector3d::Constant(-(radius + 3 * step));
  f.values.resize(std::size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) f.values[f.Index(i, j, k)] = float(f.Position(i, j, k).norm() - radius);
  return f;
}

TEST(SurfaceNets, ASphereIsClosedOutwardAndOnItsSurface) {
  const TriangleMesh m = SurfaceNets(Sphere(10, 0.5));
  EXPECT_TRUE(sherd::testing::Watertight(m));
  double worst = 0;
  for (const auto& v : m.vertices) worst = std::max(worst, std::abs(double(v.norm()) - 10));
  EXPECT_LT(worst, 0.1);
  const double volume = SignedVolume(m), truth = 4.0 / 3.0 * M_PI * 1000;
  EXPECT_NEAR(volume, truth, 0.02 * truth);  // positive: the triangles face outward
}

TEST(SurfaceNets, BadGridsAreRefused) {
  VoxelField f;
  f.nx = f.ny = f.nz = 1;
  f.values = {1.0f};
  EXPECT_THROW(SurfaceNets(f), InputError);
  f.nx = f.ny = f.nz = 3;
  EXPECT_THROW(SurfaceNets(f), InputError);  // 1 value for 27 samples
}

}  // namespace
}  // namespace sherd
