// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/meshing/poisson_mesh.h"
#include "host/meshing/cgal_poisson.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "common/base/error.h"
#include "common/io/obj.h"
#include "common/sim/builtin_objects.h"
#include "tests/cli_util.h"
#include "tests/host/meshing/mesh_checks.h"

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

class PoissonMeshBy : public ::testing::TestWithParam<PoissonMethod> {};

TEST_P(PoissonMeshBy, ClosesAnOpenSphereOnTheTrueSurface) {
  if (GetParam() == PoissonMethod::kCgal && !CgalPoissonBuilt()) GTEST_SKIP() << "built without CGAL";
  std::mt19937 rng(1);
  PoissonOptions o;
  o.method = GetParam();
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
  const double rms = std::sqrt(sum / double(n));
  std::printf("%s: %zu triangles, RMS %.4f mm, max %.3f mm from the sphere\n", PoissonMethodName(o.method),
              m.triangles.size(), rms, worst);
  EXPECT_LT(worst, 0.5);
  // Screened, its vertices then moved onto the points' quadrics: ten times nearer than
  // CGAL's unscreened Poisson (0.006 against 0.068 mm).
  EXPECT_LT(rms, o.method == PoissonMethod::kScreened ? 0.015 : 0.1);
  EXPECT_GT(m.SurfaceArea(), 0.9 * 4 * M_PI * 900);  // and the hole is closed
  EXPECT_GT(SignedVolume(m), 0.9 * 4.0 / 3.0 * M_PI * 27000);  // facing outward
}

INSTANTIATE_TEST_SUITE_P(Methods, PoissonMeshBy, ::testing::Values(PoissonMethod::kScreened, PoissonMethod::kCgal),
                         [](const auto& p) { return std::string(PoissonMethodName(p.param)); });

TEST(PoissonMesh, MethodsAreNamed) {
  EXPECT_EQ(PoissonMethodFromName("screened"), PoissonMethod::kScreened);
  if (CgalPoissonBuilt())
    EXPECT_EQ(PoissonMethodFromName("cgal"), PoissonMethod::kCgal);
  else  // a build without CGAL says so by name
    EXPECT_THROW(PoissonMethodFromName("cgal"), InputError);
  EXPECT_THROW(PoissonMethodFromName("ball-pivoting"), InputError);
}

// Points on a cylinder of radius 20 mm about z, and on both faces of a 1 mm wall (the
// plane x = 40 facing +x, x = 39 facing -x), about 0.3 mm apart.
PointCloud CylinderAndWall() {
  PointCloud c;
  for (int k = 0; k < 100; ++k)
    for (int i = 0; i < 420; ++i) {
      const double a = 2 * M_PI * i / 420;
      c.positions.emplace_back(float(20 * std::cos(a)), float(20 * std::sin(a)), float(0.3 * k));
      c.normals.emplace_back(float(std::cos(a)), float(std::sin(a)), 0.0f);
    }
  for (int k = 0; k < 100; ++k)
    for (int j = 0; j < 100; ++j)
      for (int face = 0; face < 2; ++face) {
        c.positions.emplace_back(face ? 39.0f : 40.0f, float(0.3 * j), float(0.3 * k));
        c.normals.emplace_back(face ? -1.0f : 1.0f, 0.0f, 0.0f);
      }
  return c;
}

TEST(ProjectToPoints, VerticesLandOnTheCurvedSurfaceAndTheirOwnFace) {
  const PointCloud c = CylinderAndWall();
  TriangleMesh m;
  // A vertex 0.2 mm outside the cylinder, one 0.2 mm outside the wall's +x face (0.3 mm
  // from its -x face, whose points face away), and one far from every point.
  m.vertices = {{20.2f, 0.05f, 15.0f}, {40.2f, 15.0f, 15.0f}, {0.0f, 0.0f, 100.0f}};
  m.triangles = {{0, 1, 2}};
  m.normals = {};
  // The triangle's normal is what the projection trusts for the vertices' side; these
  // three face +x, which is right for the first two.
  const Eigen::Vector3f n = (m.vertices[1] - m.vertices[0]).cross(m.vertices[2] - m.vertices[0]);
  if (n.x() < 0) std::swap(m.triangles[0][1], m.triangles[0][2]);
  const KnnIndex index(c.positions);
  const double r = 4 * MedianSpacing(c, index);
  EXPECT_NEAR(MedianSpacing(c, index), 0.3, 0.01);
  EXPECT_EQ(ProjectToPoints(&m, c, index, r), 2);
  // On the cylinder despite its curvature (a plane through the points would sit inside it
  // by r^2 / 4R, about 0.02 mm).
  EXPECT_NEAR(Eigen::Vector2f(m.vertices[0].x(), m.vertices[0].y()).norm(), 20.0, 0.002);
  EXPECT_NEAR(m.vertices[1].x(), 40.0, 1e-3);  // its own face, not the wall's middle
  EXPECT_EQ(m.vertices[2], Eigen::Vector3f(0, 0, 100));
  EXPECT_THROW(ProjectToPoints(&m, PointCloud{c.positions, {}, {}, {}}, index, r), InputError);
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
  EXPECT_THROW(PoissonMesh(c), InputError);  // all in one place
  PoissonOptions cgal;
  cgal.method = PoissonMethod::kCgal;
  EXPECT_THROW(PoissonMesh(c, cgal), InputError);  // too few points, or no CGAL in this build
  PoissonOptions o;
  o.min_angle_deg = 45;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace sherd
