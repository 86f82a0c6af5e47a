// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/ppf.h"

#include <gtest/gtest.h>

#include <random>

#include "common/base/error.h"
#include "common/geometry/transform.h"

namespace sherd {
namespace {

// A rough patch, z = f(x, y) over 40 x 40 mm, with its normals, sampled at random.
PointCloud RoughPatch(unsigned seed, int points) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-20, 20);
  auto z = [](double x, double y) {
    return 1.5 * std::sin(0.4 * x + 0.3) * std::cos(0.25 * y) + 0.6 * std::sin(0.9 * x * y / 20 + 1.0) + 0.3 * std::cos(1.7 * y);
  };
  PointCloud c;
  for (int i = 0; i < points; ++i) {
    const double x = u(rng), y = u(rng), h = 1e-4;
    const Eigen::Vector3d n(-(z(x + h, y) - z(x - h, y)) / (2 * h), -(z(x, y + h) - z(x, y - h)) / (2 * h), 1);
    c.positions.push_back(Eigen::Vector3f(float(x), float(y), float(z(x, y))));
    c.normals.push_back(n.normalized().cast<float>());
  }
  return c;
}

TEST(Ppf, FindsThePoseOfARoughPatch) {
  const PointCloud model = RoughPatch(1, 500);
  Rigid3d truth = Rigid3d::Identity();
  truth.linear() = Eigen::AngleAxisd(2.2, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
  truth.translation() = Eigen::Vector3d(120, -35, 60);
  // The scene: other samples of the same surface, moved, with a distractor beside it.
  PointCloud scene = RoughPatch(2, 500);
  TransformCloud(&scene, truth);
  PointCloud other = RoughPatch(3, 300);
  for (auto& p : other.positions) p = Eigen::Vector3f(p.y() + 60, p.z() - 80, p.x() + 10);
  for (auto& n : other.normals) n = Eigen::Vector3f(n.y(), n.z(), n.x());
  scene.Append(other);

  PpfOptions o;
  const PpfModel ppf(model, o);
  EXPECT_GT(ppf.pairs(), 1000u);
  const auto poses = ppf.Match(scene);
  ASSERT_FALSE(poses.empty());
  const Rigid3d err = truth.inverse() * poses[0].scene_from_model;
  EXPECT_LT(RotationAngle(err) * 180 / M_PI, 6);
  EXPECT_LT((poses[0].scene_from_model * Eigen::Vector3d::Zero() - truth * Eigen::Vector3d::Zero()).norm(), 3);
  if (poses.size() > 1) {
    EXPECT_GT(poses[0].votes, poses[1].votes);
  }
}

// A flat plate beside a rough patch, and the same moved: the plate's pairs all share a few
// features (normals parallel, square to the line between them), which tell no pose.
TEST(Ppf, FeaturesTheWholeSurfaceSharesDoNotVote) {
  auto plate_and_patch = [](unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-30, 30);
    PointCloud c = RoughPatch(seed, 500);
    for (int i = 0; i < 1500; ++i) {
      c.positions.push_back(Eigen::Vector3f(u(rng) + 55, u(rng), 0));
      c.normals.push_back(Eigen::Vector3f::UnitZ());
    }
    return c;
  };
  const PointCloud model = plate_and_patch(1);
  Rigid3d truth = Rigid3d::Identity();
  truth.linear() = Eigen::AngleAxisd(-1.1, Eigen::Vector3d(1, 0.4, -0.2).normalized()).toRotationMatrix();
  truth.translation() = Eigen::Vector3d(-40, 70, 15);
  PointCloud scene = plate_and_patch(2);
  TransformCloud(&scene, truth);
  PpfOptions all;
  all.max_key_share = 1e9;
  EXPECT_EQ(PpfModel(model, all).dropped_pairs(), 0u);
  const PpfModel ppf(model, PpfOptions{});
  // Most of the plate's pairs go; the patch's stay. With every feature voting, the plate's
  // out-voted the patch: the pose found was 90 degrees and 73 mm off.
  EXPECT_GT(ppf.dropped_pairs(), ppf.pairs());
  EXPECT_GT(ppf.pairs(), 50000u);
  const auto poses = ppf.Match(scene);
  ASSERT_FALSE(poses.empty());
  const Rigid3d err = truth.inverse() * poses[0].scene_from_model;
  EXPECT_LT(RotationAngle(err) * 180 / M_PI, 6);
  EXPECT_LT((poses[0].scene_from_model * Eigen::Vector3d::Zero() - truth * Eigen::Vector3d::Zero()).norm(), 3);
}

TEST(Ppf, RefusesCloudsWithoutNormals) {
  PointCloud bare;
  bare.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW(PpfModel(bare, PpfOptions{}), InputError);
  PpfOptions bad;
  bad.max_distance_mm = 1;
  EXPECT_THROW(bad.Check(), InputError);
  PpfOptions no_keys;
  no_keys.max_key_share = 0;
  EXPECT_THROW(no_keys.Check(), InputError);
}

}  // namespace
}  // namespace sherd
