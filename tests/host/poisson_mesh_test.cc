// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/poisson_mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "../cli_util.h"
#include "mesh_checks.h"
#include "common/error.h"
#include "common/obj.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;

// Points on a sphere of radius 30 mm with outward normals, the lower cap missing (the
// part standing on a platter, never seen).
PointCloud OpenSphere(int n, std::mt19937& rng) {
  std::normal_distribution<float> g(0, 1);
  PointCloud c;
  while (int(c.size()) < n) {
    const Eigen::Vector3f d = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    if (d.z() < -0.8f) continue;
    c.positions.push_back(30 * d);
    c.normals.push_back(d);
  }
  return c;
}

TEST(PoissonMesh, ClosesAnOpenSphereOnTheTrueSurface) {
  std::mt19937 rng(1);
  PoissonOptions o;
  o.sample_mm = 1.0;
  const TriangleMesh m = PoissonMesh(OpenSphere(15000, rng), o);
  ASSERT_GT(m.triangles.size(), 5000u);
  EXPECT_TRUE(sherd::testing::Watertight(m));
  // Where there were points, away from the hole's rim, the surface is on the sphere.
  double worst = 0, sum = 0;
  long n = 0;
  for (const auto& v : m.vertices)
    if (v.z() > -0.5f * 30) {
      const double e = std::abs(double(v.norm()) - 30);
      worst = std::max(worst, e), sum += e * e, ++n;
    }
  // (Poisson without screening draws a curved surface slightly inwards: ~0.07 mm here.)
  EXPECT_LT(worst, 0.5);
  EXPECT_LT(std::sqrt(sum / double(n)), 0.1);
  EXPECT_GT(m.SurfaceArea(), 0.9 * 4 * M_PI * 900);  // and the hole is closed
}

TEST(PoissonMesh, WritesPlyStlAndObj) {
  std::mt19937 rng(2);
  PoissonOptions o;
  o.sample_mm = 2;
  const TriangleMesh m = PoissonMesh(OpenSphere(5000, rng), o);
  const fs::path dir = sherd::testing::ScratchDir("sherd_poisson_mesh_test");
  fs::create_directories(dir);
  WriteMesh(dir / "m.ply", m);
  WriteMesh(dir / "m.OBJ", m);
  WriteMesh(dir / "m.stl", m);
  EXPECT_EQ(ReadMesh(dir / "m.ply").triangles.size(), m.triangles.size());
  EXPECT_EQ(ReadMesh(dir / "m.OBJ").triangles.size(), m.triangles.size());
  EXPECT_EQ(fs::file_size(dir / "m.stl"), 84 + 50 * m.triangles.size());
  EXPECT_THROW(WriteMesh(dir / "m.xyz", m), InputError);
  fs::remove_all(dir);
}

TEST(PoissonMesh, BadInputIsRefused) {
  PointCloud c;
  c.positions.assign(10, Eigen::Vector3f::Zero());
  EXPECT_THROW(PoissonMesh(c), InputError);  // no normals
  c.normals.assign(10, Eigen::Vector3f::UnitZ());
  EXPECT_THROW(PoissonMesh(c), InputError);  // too few points
  PoissonOptions o;
  o.min_angle_deg = 45;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace sherd
