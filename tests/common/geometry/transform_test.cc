// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/geometry/transform.h"

#include <gtest/gtest.h>

#include <numbers>

#include "common/base/error.h"

namespace sherd {
namespace {

TEST(Transform, RowMajorRoundTrip) {
  Rigid3d t = RotZ(0.3);
  t.translation() = Eigen::Vector3d(1, -2, 3);
  const auto m = RowMajor(t);
  EXPECT_DOUBLE_EQ(m[3], 1);
  EXPECT_DOUBLE_EQ(m[7], -2);
  EXPECT_DOUBLE_EQ(m[11], 3);
  EXPECT_DOUBLE_EQ(m[15], 1);
  const Rigid3d back = RigidFromRowMajor(m, "t");
  EXPECT_TRUE(back.matrix() == t.matrix()) << "what Sherd writes is read back to the bit";
}

TEST(Transform, ARotationWrittenToFewDigitsIsMadeOrthonormal) {
  // As another tool writes it: a rotation rounded to 5 decimals, orthogonal to ~1e-5 only.
  Rigid3d t = Rigid3d::Identity();
  t.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  std::array<double, 16> m = RowMajor(t);
  for (double& v : m) v = std::round(v * 1e5) / 1e5;
  auto ortho = [](const Eigen::Matrix3d& r) {
    return (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  };
  Eigen::Matrix3d r;
  r << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  ASSERT_GT(ortho(r), 1e-6);
  const Rigid3d back = RigidFromRowMajor(m, "t");
  EXPECT_LT(ortho(back.linear()), 1e-14);
  EXPECT_NEAR(back.linear().determinant(), 1, 1e-14);
  EXPECT_LT(RotationAngle(back.inverse() * t), 1e-5);
}

TEST(Transform, RejectsNonRigid) {
  std::array<double, 16> m = RowMajor(Rigid3d::Identity());
  m[0] = 2;  // a scale
  EXPECT_THROW(RigidFromRowMajor(m, "t"), InputError);
  m[0] = 1.01;  // a scale of 1 %: not a rounding, refused with the figure
  try {
    RigidFromRowMajor(m, "pose.txt");
    ADD_FAILURE() << "a 1 % scale was taken as a rotation";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pose.txt: rotation part is not a proper rotation (|R R^T - I| = 0.0201"),
              std::string::npos)
        << e.what();
  }
  m = RowMajor(Rigid3d::Identity());
  m[0] = -1;  // a reflection
  EXPECT_THROW(RigidFromRowMajor(m, "t"), InputError);
  m = RowMajor(Rigid3d::Identity());
  m[14] = 0.5;
  EXPECT_THROW(RigidFromRowMajor(m, "t"), InputError);
}

TEST(Transform, RotZTurnsCounterClockwise) {
  const Eigen::Vector3d p = RotZ(std::numbers::pi / 2) * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(p.x(), 0, 1e-15);
  EXPECT_NEAR(p.y(), 1, 1e-15);
  EXPECT_NEAR(RotationAngle(RotZ(0.25)), 0.25, 1e-12);
}

TEST(Transform, LookAtIsOpenCvCamera) {
  const Rigid3d world_from_camera = LookAt({0, -400, 0}, {0, 0, 0}, {0, 0, 1});
  // z forward toward the target, y down (against world up), x right.
  EXPECT_LT((world_from_camera.linear().col(2) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  EXPECT_LT((world_from_camera.linear().col(1) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((world_from_camera.linear().col(0) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
  EXPECT_NEAR(world_from_camera.linear().determinant(), 1, 1e-12);
}

TEST(Transform, FitRigidRecoversAMotion) {
  Rigid3d truth = Rigid3d::Identity();
  truth.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  truth.translation() = Eigen::Vector3d(10, -20, 30);
  std::vector<Eigen::Vector3f> from = {{0, 0, 0}, {50, 0, 0}, {0, 40, 0}, {0, 0, 30}, {10, 20, 5}}, to;
  for (const auto& p : from) to.push_back((truth * p.cast<double>()).cast<float>());
  const Rigid3d fit = FitRigid(from, to);
  EXPECT_LT(RotationAngle(fit.inverse() * truth), 1e-5);
  EXPECT_LT((fit.translation() - truth.translation()).norm(), 1e-3);
  EXPECT_THROW(FitRigid({from[0], from[1]}, {to[0], to[1]}), InputError);
}

TEST(Transform, SamePoseWithinAnAngleAndADistanceAboutAPoint) {
  const Eigen::Vector3d about(100, 0, 0);
  const Rigid3d a = RotZ(0.3);
  // Turned 2 degrees about the origin: the point 100 mm out moves 3.5 mm.
  const Rigid3d b = RotZ(0.3 + 2 * std::numbers::pi / 180);
  EXPECT_TRUE(SamePose(a, b, about, 3 * std::numbers::pi / 180, 4));
  EXPECT_FALSE(SamePose(a, b, about, 3 * std::numbers::pi / 180, 3));
  EXPECT_FALSE(SamePose(a, b, about, 1 * std::numbers::pi / 180, 4));
  // Turned about the point itself: only the angle differs.
  const Rigid3d c = a * Eigen::Translation3d(about) * RotZ(0.1) * Eigen::Translation3d(-about);
  EXPECT_TRUE(SamePose(a, c, about, 0.11, 1e-9));
  EXPECT_FALSE(SamePose(a, c, about, 0.09, 1e-9));
  EXPECT_TRUE(SamePose(a, a, about, 0, 0));
}

}  // namespace
}  // namespace sherd
