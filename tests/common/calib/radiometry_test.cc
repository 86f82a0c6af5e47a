// SPDX-License-Identifier: GPL-3.0-or-later
// The colours' white level and the projector's falloff from a board's paper, on contrast
// images made by Lambert's law for the held poses an operator shows the virtual rig.
#include "common/calib/radiometry.h"

#include <gtest/gtest.h>

#include <random>

#include "common/base/error.h"
#include "common/sim/board_poses.h"
#include "common/sim/render.h"

namespace sherd {
namespace {

struct Light {
  double white_level = 200, reference_mm = 400, falloff = 2;
};

// white - black per camera pixel: paper or ink by the board's print, lit where the projector
// reaches, with the camera's noise of 2 grey levels.
cv::Mat Contrast(const VirtualRigModel& rig, const BoardSpec& board, const Rigid3d& camera_from_board, const Light& l,
                 std::mt19937& rng) {
  const cv::Mat print = board.Print(64);
  const PinholeCamera& cam = rig.camera;
  cv::Mat out(cam.height, cam.width, CV_32F, cv::Scalar(0));
  const Eigen::Vector3d n = camera_from_board.linear().col(2), o = camera_from_board.translation();
  const Eigen::Vector3d projector = rig.camera_from_projector.translation();
  const Rigid3d projector_from_camera = rig.camera_from_projector.inverse();
  std::normal_distribution<double> noise(0, 2);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      Eigen::Vector3d ray;
      if (!cam.Unproject(Eigen::Vector2d(x, y), &ray)) continue;
      const Eigen::Vector3d p = n.dot(o) / n.dot(ray) * ray, q = camera_from_board.inverse() * p;
      const int u = int(q.x() / board.square_mm * 64), v = int(q.y() / board.square_mm * 64);
      if (u < 0 || v < 0 || u >= print.cols || v >= print.rows) continue;
      Eigen::Vector2d uv;
      if (!rig.projector.intrinsics.Project(projector_from_camera * p, &uv) || !rig.projector.intrinsics.InImage(uv))
        continue;
      const double albedo = print.at<std::uint8_t>(v, u) > 127 ? board.white_albedo : 0.04;
      const double d = (projector - p).norm(), cos_theta = std::abs(n.dot(projector - p)) / d;
      out.at<float>(y, x) =
          float(l.white_level * albedo * cos_theta * std::pow(l.reference_mm / d, l.falloff) + noise(rng));
    }
  return out;
}

std::vector<RadiometryView> Views(const VirtualRigModel& rig, const BoardSpec& board, const std::vector<Rigid3d>& poses,
                                  const Light& light) {
  std::mt19937 rng(5);
  std::vector<RadiometryView> views;
  for (std::size_t k = 0; k < poses.size(); ++k)
    views.push_back({"held_" + std::to_string(k), poses[k], Contrast(rig, board, poses[k], light, rng)});
  return views;
}

TEST(Radiometry, WhiteLevelAndFalloffOfTheProjector) {
  const VirtualRigModel rig = VirtualRigModel::Default();
  BoardSpec board;
  board.white_albedo = 0.8;
  const std::vector<Rigid3d> poses = HeldBoardPoses(rig, board, {.count = 8});
  for (const double falloff : {2.0, 0.0}) {
    const Light light{.white_level = 190, .reference_mm = 400, .falloff = falloff};
    const RadiometryResult r =
        CalibrateRadiometry(board, Views(rig, board, poses, light), rig.camera, rig.camera_from_projector, 8000, 1);
    // At the light's own reference distance, whatever distance the fit took as its own.
    const double level = r.radiometry.white_level * std::pow(r.radiometry.reference_mm / 400, r.radiometry.falloff);
    std::printf("falloff %.0f: measured %.3f, white level %.2f (truth 190), residual %.4f, %ld samples, "
                "distances x%.2f\n", falloff, r.radiometry.falloff, level, r.rms_log, r.samples, r.distance_ratio);
    EXPECT_NEAR(r.radiometry.falloff, falloff, 0.05);
    EXPECT_NEAR(level / 190, 1, 0.005);
    EXPECT_EQ(r.radiometry.exposure_us, 8000);
    EXPECT_TRUE(r.warnings.empty());
  }
}

TEST(Radiometry, FlatPosesKeepThePhysicsAndSaySo) {
  const VirtualRigModel rig = VirtualRigModel::Default();
  BoardSpec board;  // a small one, square on: its paper is all about one distance from the projector
  board.squares_x = 4, board.squares_y = 3;
  const std::vector<Rigid3d> square_on = {HeldBoardPoses(rig, board, {.count = 1}).front()};
  const RadiometryResult r = CalibrateRadiometry(board, Views(rig, board, square_on, {}), rig.camera,
                                                 rig.camera_from_projector, 16000, 1);
  EXPECT_LT(r.distance_ratio, 1.1);
  EXPECT_EQ(r.radiometry.falloff, 2);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("falloff"), std::string::npos) << r.warnings[0];
}

TEST(Radiometry, NoPaperInTheLightIsNamed) {
  const VirtualRigModel rig = VirtualRigModel::Default();
  const BoardSpec board;
  std::vector<RadiometryView> views = {
      {"held_000", HeldBoardPoses(rig, board, {.count = 1}).front(),
       cv::Mat(rig.camera.height, rig.camera.width, CV_32F, cv::Scalar(0))}};
  try {
    CalibrateRadiometry(board, views, rig.camera, rig.camera_from_projector, 16000, 1);
    FAIL() << "no paper was lit";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("only 0 samples"), std::string::npos) << e.what();
  }
  views[0].contrast = cv::Mat(10, 10, CV_32F);
  EXPECT_THROW(CalibrateRadiometry(board, views, rig.camera, rig.camera_from_projector, 16000, 1), InputError);
}

}  // namespace
}  // namespace sherd
