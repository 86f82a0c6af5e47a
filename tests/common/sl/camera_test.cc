// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/camera.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "common/base/error.h"

namespace sherd {
namespace {

PinholeCamera Camera(std::vector<double> d) {
  PinholeCamera c;
  c.width = 1280;
  c.height = 1024;
  c.fx = 1800;
  c.fy = 1790;
  c.cx = 641.3;
  c.cy = 508.7;
  c.distortion = std::move(d);
  return c;
}

const std::vector<std::vector<double>> kModels = {
    {},
    {-0.12, 0.08, 0.001, -0.0007},
    {-0.12, 0.08, 0.001, -0.0007, -0.02},
    {0.3, -0.1, 0.001, -0.0007, 0.02, 0.42, -0.12, 0.05},
    {-0.1, 0.05, 0.001, -0.0007, 0.01, 0.02, 0.01, 0.0, 0.002, -0.001, 0.0015, 0.0004},
};

class CameraModels : public ::testing::TestWithParam<std::vector<double>> {};

TEST_P(CameraModels, ProjectMatchesOpenCv) {
  const PinholeCamera cam = Camera(GetParam());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 200; ++i) pts.emplace_back(u(rng) * 400, u(rng) * 400, 350 + 100 * (u(rng) + 0.3));
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  std::vector<cv::Point2d> cv_px;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cam.distortion, cv_px);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d px;
    ASSERT_TRUE(cam.Project({pts[i].x, pts[i].y, pts[i].z}, &px));
    EXPECT_NEAR(px.x(), cv_px[i].x, 1e-9);
    EXPECT_NEAR(px.y(), cv_px[i].y, 1e-9);
  }
}

TEST_P(CameraModels, UnprojectInvertsProjectAcrossTheImage) {
  const PinholeCamera cam = Camera(GetParam());
  for (int y = 0; y < cam.height; y += 97)
    for (int x = 0; x < cam.width; x += 89) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(cam.Unproject(Eigen::Vector2d(x, y), &ray));
      EXPECT_NEAR(ray.norm(), 1, 1e-12);
      Eigen::Vector2d px;
      ASSERT_TRUE(cam.Project(ray * 400, &px));
      EXPECT_NEAR(px.x(), x, 1e-8);
      EXPECT_NEAR(px.y(), y, 1e-8);
    }
}

TEST_P(CameraModels, UndistortAtLeastAsAccurateAsOpenCv) {
  const PinholeCamera cam = Camera(GetParam());
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  std::vector<cv::Point2d> px = {{0, 0}, {1279, 1023}, {640, 512}, {100, 900}, {1200, 50}};
  std::vector<cv::Point2d> cv_xy;
  cv::undistortPoints(px, cv_xy, K, cam.distortion);
  for (std::size_t i = 0; i < px.size(); ++i) {
    Eigen::Vector2d xy;
    ASSERT_TRUE(cam.Undistort(Eigen::Vector2d((px[i].x - cam.cx) / cam.fx, (px[i].y - cam.cy) / cam.fy), &xy));
    const Eigen::Vector2d back = cam.Distort(xy);
    const Eigen::Vector2d target((px[i].x - cam.cx) / cam.fx, (px[i].y - cam.cy) / cam.fy);
    const double ours = (back - target).norm() * cam.fx;
    const double theirs = (cam.Distort({cv_xy[i].x, cv_xy[i].y}) - target).norm() * cam.fx;
    EXPECT_LT(ours, 1e-9) << "pixel residual of our undistortion";
    EXPECT_LE(ours, theirs + 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(OpenCvModels, CameraModels, ::testing::ValuesIn(kModels));

TEST(Camera, CheckRejectsBadModels) {
  PinholeCamera c = Camera({});
  EXPECT_NO_THROW(c.Check());
  c.distortion = {0.1, 0.2, 0.3};
  EXPECT_THROW(c.Check(), InputError);
  c.distortion.assign(14, 0.0);
  EXPECT_THROW(c.Check(), InputError);
  c = Camera({});
  c.fx = -1;
  EXPECT_THROW(c.Check(), InputError);
  c = Camera({});
  c.width = 0;
  EXPECT_THROW(c.Check(), InputError);
}

TEST(Camera, BehindTheCameraDoesNotProject) {
  const PinholeCamera c = Camera({});
  Eigen::Vector2d px;
  EXPECT_FALSE(c.Project({0, 0, -1}, &px));
  EXPECT_FALSE(c.Project({1, 1, 0}, &px));
}

}  // namespace
}  // namespace sherd
