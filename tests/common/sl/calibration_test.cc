// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/calibration.h"

#include <gtest/gtest.h>

#include "tests/cli_util.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "common/base/error.h"
#include "common/sim/render.h"

namespace sherd {
namespace {

Calibration Sample() {
  Calibration c = VirtualRigModel::Default().TrueCalibration();
  c.cameras[0].intrinsics.distortion = {-0.1, 0.02, 0.001, 0.0005, 0.003};
  c.cameras[0].reprojection_rms_px = 0.12;
  c.projector.distortion = {0.05, -0.01, 0, 0};
  c.direction = -1;
  c.steps_per_turn = 28800;
  return c;
}

TEST(Calibration, RoundTrip) {
  const Calibration a = Sample();
  const Calibration b = ParseCalibration(SerializeCalibration(a), "mem");
  ASSERT_EQ(b.cameras.size(), 1u);
  EXPECT_EQ(b.cameras[0].intrinsics.distortion, a.cameras[0].intrinsics.distortion);
  EXPECT_EQ(b.cameras[0].intrinsics.fx, a.cameras[0].intrinsics.fx);
  EXPECT_EQ(b.projector.distortion, a.projector.distortion);
  EXPECT_LT((b.cameras[0].camera_from_projector.matrix() - a.cameras[0].camera_from_projector.matrix()).norm(), 1e-12);
  EXPECT_LT((b.cameras[0].camera_from_turntable.matrix() - a.cameras[0].camera_from_turntable.matrix()).norm(), 1e-12);
  EXPECT_EQ(b.direction, -1);
  EXPECT_EQ(b.steps_per_turn, 28800);
  EXPECT_EQ(b.cameras[0].reprojection_rms_px, 0.12);
}

void ExpectRejected(const std::function<void(nlohmann::json&)>& edit, const std::string& part) {
  nlohmann::json j = nlohmann::json::parse(SerializeCalibration(Sample()));
  edit(j);
  try {
    ParseCalibration(j.dump(), "cal.json");
    FAIL() << "accepted; expected '" << part << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cal.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(Calibration, ErrorsNameTheKey) {
  ExpectRejected([](auto& j) { j["format"] = "other/2"; }, "expected 'sherd-calibration/1'");
  ExpectRejected([](auto& j) { j.erase("projector"); }, "missing key");
  ExpectRejected([](auto& j) { j["cameras"][0]["K"] = {1, 2, 3}; }, "cameras[0].K");
  ExpectRejected([](auto& j) { j["cameras"][0]["width"] = "wide"; }, "cameras[0].width: wrong type");
  ExpectRejected([](auto& j) { j["projector"]["camera_from_projector"][0][0] = 3.0; }, "camera_from_projector[0]");
  ExpectRejected([](auto& j) { j["turntable"]["direction"] = 0; }, "direction");
  ExpectRejected([](auto& j) { j["cameras"][0]["distortion"] = {0.1, 0.2}; }, "coefficients");
  try {
    ParseCalibration("{not json", "cal.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos);
  }
}

TEST(Calibration, ImportsOpenCvYaml) {
  const auto dir = sherd::testing::ScratchDir("sherd_cal_test");
  std::filesystem::create_directories(dir);
  const auto file = dir / "cam.yml";
  {
    cv::FileStorage fs(file.string(), cv::FileStorage::WRITE);
    fs << "image_width" << 1280 << "image_height" << 1024;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 1800, 0, 640, 0, 1801, 512, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(5, 1) << -0.1, 0.01, 0.001, 0.002, 0.0);
  }
  const PinholeCamera c = ImportOpenCvIntrinsics(file);
  EXPECT_EQ(c.width, 1280);
  EXPECT_EQ(c.fy, 1801);
  EXPECT_EQ(c.distortion.size(), 5u);
  EXPECT_EQ(c.distortion[3], 0.002);
  std::ofstream(dir / "bad.yml") << "%YAML:1.0\nfoo: 1\n";
  EXPECT_THROW(ImportOpenCvIntrinsics(dir / "bad.yml"), InputError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sherd
