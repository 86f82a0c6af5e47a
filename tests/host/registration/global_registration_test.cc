// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/global_registration.h"

#include <gtest/gtest.h>

#include <random>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"
#include "common/sim/builtin_objects.h"
#include "host/registration/icp.h"
#include "host/registration/register.h"

namespace sherd {
namespace {

PointCloud Moved(const PointCloud& c, const Rigid3d& t) {
  PointCloud out = c;
  for (auto& p : out.positions) p = (t * p.cast<double>()).cast<float>();
  for (auto& n : out.normals) n = (t.linear() * n.cast<double>()).cast<float>();
  return out;
}

Rigid3d Motion(double deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  Rigid3d m = Rigid3d::Identity();
  m.linear() = Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized()).toRotationMatrix();
  m.translation() = t;
  return m;
}

PointCloud SherdCloud() {
  TriangleMesh m = MakeSherd();
  m.ComputeVertexNormals();
  return m.ToPointCloud();
}

TEST(GlobalRegistration, FpfhDoesNotChangeWithTheObjectsPose) {
  const PointCloud a = SampleOnePerCell(SherdCloud(), 1.0);
  const PointCloud b = Moved(a, Motion(73, {1, 2, 3}, {40, -20, 10}));
  const KnnIndex ia(a.positions), ib(b.positions);
  const auto fa = ComputeFpfh(a, ia, 5), fb = ComputeFpfh(b, ib, 5);
  ASSERT_EQ(fa.size(), a.size());
  double worst = 0, total = 0;
  for (std::size_t i = 0; i < fa.size(); ++i) {
    for (std::size_t k = 0; k < 33; ++k) worst = std::max(worst, double(std::abs(fa[i][k] - fb[i][k])));
    for (float v : fa[i]) total += v;
  }
  EXPECT_LT(worst, 1.0);  // out of 100 per sub-histogram: a pair now and then falls in the next bin
  EXPECT_GT(total, 0);
}

TEST(GlobalRegistration, FindsALargeMotionWithNoPrior) {
  const PointCloud target = SherdCloud();
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  for (int trial = 0; trial < 3; ++trial) {
    const Rigid3d truth = Motion(60 + 50 * trial, {g(rng), g(rng), g(rng)}, {g(rng) * 50, g(rng) * 50, g(rng) * 50});
    // The source: the target moved away (so target_from_source is truth^-1), thinned.
    PointCloud source = Moved(target, truth);
    PointCloud thin;
    for (std::size_t i = 0; i < source.size(); i += 2)
      thin.positions.push_back(source.positions[i]), thin.normals.push_back(source.normals[i]);
    GlobalOptions o;
    o.voxel_mm = 1.5, o.feature_radius_mm = 7.5, o.inlier_mm = 2.25;
    const GlobalResult r = AlignGlobal(thin, target, o);
    const Rigid3d error = r.target_from_source * truth;
    EXPECT_LT(RotationAngle(error) * 180 / M_PI, 3) << "trial " << trial;
    EXPECT_LT(error.translation().norm(), 3) << "trial " << trial;
    EXPECT_GT(r.fitness, 0.8);
    // And ICP finishes the job.
    const KnnIndex index(target.positions);
    IcpOptions icp;
    icp.max_correspondence_mm = 3, icp.kernel_scale_mm = 1;
    const IcpResult fine = AlignPointToPlane(thin, target, index, r.target_from_source, icp);
    EXPECT_LT(RotationAngle(fine.target_from_source * truth) * 180 / M_PI, 0.05) << "trial " << trial;
  }
}

// Joining two models: found again from any pose, and refused when they are not one object.
TEST(GlobalRegistration, JoinFindsTheSameObjectAndRefusesAnother) {
  const PointCloud target = SampleOnePerCell(SherdCloud(), 0.5);
  const Rigid3d truth = Motion(140, {1, -2, 0.5}, {30, 60, -20});
  const PointCloud source = Moved(target, truth);
  RegisterOptions o;
  o.global.voxel_mm = 1.5, o.global.feature_radius_mm = 7.5, o.global.inlier_mm = 2.25;
  const JoinResult j = JoinModels(source, target, o);
  EXPECT_GE(j.attempts, 1);
  EXPECT_GT(j.icp.fitness, 0.9);
  EXPECT_LT(RotationAngle(j.target_from_source * truth) * 180 / M_PI, 0.05);
  // A ball is no part of a sherd.
  PointCloud ball;
  std::mt19937 rng(9);
  std::normal_distribution<float> g(0, 1);
  for (int i = 0; i < 6000; ++i) {
    const Eigen::Vector3f d = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
    ball.positions.push_back(12 * d), ball.normals.push_back(d);
  }
  try {
    JoinModels(ball, target, o);
    FAIL() << "a ball was joined to a sherd";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("joining"), std::string::npos) << e.what();
  }
}

TEST(GlobalRegistration, BadInputIsRefused) {
  PointCloud c = SherdCloud();
  PointCloud no_normals = c;
  no_normals.normals.clear();
  EXPECT_THROW(AlignGlobal(no_normals, c), InputError);
  GlobalOptions o;
  o.feature_radius_mm = 1;  // not above the voxel
  EXPECT_THROW(AlignGlobal(c, c, o), InputError);
  PointCloud tiny;
  tiny.positions.assign(3, Eigen::Vector3f::Zero());
  tiny.normals.assign(3, Eigen::Vector3f::UnitZ());
  EXPECT_THROW(AlignGlobal(tiny, c), InputError);
}

}  // namespace
}  // namespace sherd
