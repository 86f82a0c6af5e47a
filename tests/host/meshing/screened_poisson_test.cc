// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/meshing/screened_poisson.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/base/error.h"
#include "common/sim/builtin_objects.h"
#include "host/meshing/marching_tetrahedra.h"
#include "tests/host/meshing/mesh_checks.h"

namespace sherd {
namespace {

// Points on a sphere with outward normals, the lower cap missing (the part standing on a
// platter, never seen).
PointCloud OpenSphere(double radius, int n, std::mt19937& rng) {
  std::normal_distribution<float> g(0, 1);
  PointCloud c;
  while (int(c.size()) < n) {
    const Eigen::Vector3f d = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    if (d.z() < -0.8f) continue;
    c.positions.push_back(float(radius) * d + Eigen::Vector3f(5, -3, 12));
    c.normals.push_back(d);
  }
  return c;
}

double RmsFromSphere(const TriangleMesh& m, double radius, double* worst) {
  double sum = 0;
  long n = 0;
  *worst = 0;
  for (const auto& v : m.vertices) {
    const Eigen::Vector3f d = v - Eigen::Vector3f(5, -3, 12);
    if (d.z() < -0.5f * float(radius)) continue;  // away from the hole's rim
    const double e = std::abs(double(d.norm()) - radius);
    *worst = std::max(*worst, e), sum += e * e, ++n;
  }
  return std::sqrt(sum / double(n));
}

TEST(ScreenedPoisson, ClosesAnOpenSphereOnTheTrueSurface) {
  std::mt19937 rng(1);
  const PointCloud cloud = OpenSphere(30, 20000, rng);
  ScreenedPoissonOptions o;
  o.voxel_mm = 1;
  o.coarse_cells = 16;
  ScreenedPoissonReport rep;
  const VoxelField f = ScreenedPoissonField(cloud, o, &rep);
  ASSERT_GE(rep.grids.size(), 3u) << "a cascade of grids, not one";
  for (const auto& g : rep.grids) {
    std::printf("grid %.2f mm: %ld of %ld nodes solved, %d iterations, residual %.2g\n", g.step_mm, g.unknowns, g.nodes,
                g.iterations, g.relative_residual);
    EXPECT_LE(g.relative_residual, 1e-3);
  }
  EXPECT_LT(rep.grids.back().unknowns, rep.grids.back().nodes / 2) << "the finest grid is solved in a band";
  const TriangleMesh m = MarchingTetrahedra(f);
  EXPECT_TRUE(sherd::testing::Watertight(m));
  double worst = 0;
  const double rms = RmsFromSphere(m, 30, &worst);
  std::printf("screened: RMS %.4f mm, max %.3f mm from the sphere\n", rms, worst);
  // (CGAL's unscreened Poisson on these points, sampled at 1 mm: 0.066 mm RMS, 0.35 mm max.)
  EXPECT_LT(rms, 0.065);
  EXPECT_LT(worst, 0.35);
  EXPECT_GT(SignedVolume(m), 0.9 * 4.0 / 3.0 * M_PI * 27000);  // closed over the hole, outward

  // Screening holds the surface to the points: harder, nearer; none, farther.
  double ignored = 0;
  o.screening = 0;
  const double plain = RmsFromSphere(MarchingTetrahedra(ScreenedPoissonField(cloud, o)), 30, &ignored);
  o.screening = 64;
  const double hard = RmsFromSphere(MarchingTetrahedra(ScreenedPoissonField(cloud, o)), 30, &ignored);
  std::printf("RMS: unscreened %.4f mm, alpha 4 %.4f mm, alpha 64 %.4f mm\n", plain, rms, hard);
  EXPECT_LT(rms, plain);
  EXPECT_LT(hard, 0.9 * plain);
}

TEST(ScreenedPoisson, InwardNormalsGiveTheSameSurface) {
  std::mt19937 rng(2);
  PointCloud cloud = OpenSphere(20, 8000, rng);
  ScreenedPoissonOptions o;
  o.voxel_mm = 1;
  const VoxelField out = ScreenedPoissonField(cloud, o);
  for (auto& n : cloud.normals) n = -n;
  const VoxelField in = ScreenedPoissonField(cloud, o);
  ASSERT_EQ(in.values.size(), out.values.size());
  double worst = 0;
  for (std::size_t i = 0; i < in.values.size(); ++i)
    worst = std::max(worst, double(std::abs(in.values[i] - out.values[i])));
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(in.values[0], 0);  // outside
}

TEST(ScreenedPoisson, BadInputIsRefused) {
  PointCloud c;
  c.positions.assign(100, Eigen::Vector3f::Zero());
  EXPECT_THROW(ScreenedPoissonField(c), InputError);  // no normals
  c.positions.resize(5);
  c.normals.assign(5, Eigen::Vector3f::UnitZ());
  EXPECT_THROW(ScreenedPoissonField(c), InputError);  // too few points
  ScreenedPoissonOptions o;
  o.voxel_mm = 0;
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.band_cells = 1;
  EXPECT_THROW(o.Check(), InputError);
  // A cloud a metre across at a micrometre: refused before any memory is asked for.
  std::mt19937 rng(3);
  PointCloud big = OpenSphere(500, 100, rng);
  o = {};
  o.voxel_mm = 0.001;
  EXPECT_THROW(ScreenedPoissonField(big, o), InputError);
}

}  // namespace
}  // namespace sherd
