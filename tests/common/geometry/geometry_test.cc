// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/geometry/geometry.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/base/error.h"

namespace sherd {
namespace {

TriangleMesh UnitSquare() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(Geometry, CheckRejectsBadClouds) {
  PointCloud c;
  c.positions = {{0, 0, 0}, {1, 1, 1}};
  EXPECT_NO_THROW(c.Check());
  c.normals = {{0, 0, 1}};
  EXPECT_THROW(c.Check(), InputError);
  c.normals.clear();
  c.positions[1].x() = std::nanf("");
  EXPECT_THROW(c.Check(), InputError);
}

TEST(Geometry, MeshAreaNormalsAndIndices) {
  TriangleMesh m = UnitSquare();
  EXPECT_DOUBLE_EQ(m.SurfaceArea(), 1.0);
  m.ComputeVertexNormals();
  for (const auto& n : m.normals) EXPECT_NEAR((n - Eigen::Vector3f::UnitZ()).norm(), 0, 1e-6);
  m.triangles.push_back({0, 1, 4});
  EXPECT_THROW(m.Check(), InputError);
}

TEST(Geometry, AppendOffsetsIndices) {
  TriangleMesh a = UnitSquare(), b = UnitSquare();
  a.Append(b);
  EXPECT_EQ(a.vertices.size(), 8u);
  EXPECT_EQ(a.triangles.back(), Eigen::Vector3i(4, 6, 7));
  EXPECT_NO_THROW(a.Check());
  const BoundingBox box = a.Bounds();
  EXPECT_EQ(box.Size(), Eigen::Vector3d(1, 1, 0));
}

TEST(Geometry, CentroidIsTheMeanInDouble) {
  EXPECT_EQ(Centroid({}), Eigen::Vector3d::Zero());
  EXPECT_TRUE(Centroid({{1, 2, 3}, {3, 4, 5}}).isApprox(Eigen::Vector3d(2, 3, 4)));
  // A million points far from the origin: float sums would lose the millimetres.
  std::vector<Eigen::Vector3f> far(1000000, Eigen::Vector3f(40000.5f, 0, 0));
  far[0].x() = 40000.5f + 1000;
  EXPECT_NEAR(Centroid(far).x(), 40000.5 + 1000.0 / 1e6, 1e-6);
}

TEST(Geometry, ClosestPointOnTriangleAllRegions) {
  const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
  auto q = [&](double x, double y, double z) { return ClosestPointOnTriangle({x, y, z}, a, b, c); };
  EXPECT_EQ(q(0.5, 0.5, 3), Eigen::Vector3d(0.5, 0.5, 0));  // face
  EXPECT_EQ(q(-1, -1, 1), a);                                // vertex regions
  EXPECT_EQ(q(3, -1, 0), b);
  EXPECT_EQ(q(-1, 3, 0), c);
  EXPECT_EQ(q(1, -2, 0), Eigen::Vector3d(1, 0, 0));  // edge ab
  EXPECT_EQ(q(-2, 1, 0), Eigen::Vector3d(0, 1, 0));  // edge ac
  EXPECT_LT((q(2, 2, 0) - Eigen::Vector3d(1, 1, 0)).norm(), 1e-12);  // edge bc
}

}  // namespace
}  // namespace sherd
