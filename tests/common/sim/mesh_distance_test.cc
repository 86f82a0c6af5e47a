// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/mesh_distance.h"

#include <gtest/gtest.h>

#include <random>

#include "common/base/error.h"
#include "common/sim/builtin_objects.h"

namespace sherd {
namespace {

double BruteForce(const TriangleMesh& m, const Eigen::Vector3d& p) {
  double best = 1e300;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d c = ClosestPointOnTriangle(p, m.vertices[t[0]].cast<double>(), m.vertices[t[1]].cast<double>(),
                                                     m.vertices[t[2]].cast<double>());
    best = std::min(best, (c - p).norm());
  }
  return best;
}

TEST(MeshDistance, MatchesBruteForceOnASherd) {
  SherdOptions so;
  const TriangleMesh mesh = MakeSherd(so);
  const MeshDistance md(mesh);
  const BoundingBox box = mesh.Bounds();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 50; ++i) {  // each against every triangle: a sanitizer build's minute
    const Eigen::Vector3d p = box.min.cast<double>() + (u(rng) * 1.4 - 0.2) * (box.max - box.min).cast<double>();
    Eigen::Vector3d c;
    const double d = md.Distance(p, 1e30, &c);
    EXPECT_NEAR(d, BruteForce(mesh, p), 1e-9) << i;
    EXPECT_NEAR((c - p).norm(), d, 1e-9);
  }
}

TEST(MeshDistance, PointsOnTheSurfaceAreAtZeroAndMaxDistanceCuts) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}};
  m.triangles = {{0, 1, 2}};
  const MeshDistance md(m);
  EXPECT_NEAR(md.Distance({2, 2, 0}), 0.0, 1e-12);
  EXPECT_NEAR(md.Distance({2, 2, 3}), 3.0, 1e-12);
  EXPECT_NEAR(md.Distance({-3, -4, 0}), 5.0, 1e-12);
  EXPECT_TRUE(std::isinf(md.Distance({2, 2, 3}, 2.0)));
  EXPECT_NEAR(md.Distance({2, 2, 3}, 4.0), 3.0, 1e-12);
  const auto d = md.Distances({{1, 1, 1}, {1, 1, -2}});
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NEAR(d[0], 1.0, 1e-6);
  EXPECT_NEAR(d[1], 2.0, 1e-6);
  const auto s = SummariseErrors(d, 1.5);
  EXPECT_EQ(s.points, 2);
  EXPECT_EQ(s.beyond, 1);
  EXPECT_NEAR(s.rms_mm, std::sqrt(2.5), 1e-6);
  EXPECT_NEAR(s.max_mm, 2.0, 1e-6);
}

TEST(MeshDistance, RejectsAnEmptyMesh) { EXPECT_THROW(MeshDistance(TriangleMesh{}), InputError); }

}  // namespace
}  // namespace sherd
