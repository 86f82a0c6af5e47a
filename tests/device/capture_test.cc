// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/capture.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/image_io.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sl/calibration.h"
#include "tests/cli_util.h"
#include "tests/common/sim/paint_checks.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using sherd::testing::RunCommand;

class Capture : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = sherd::testing::ScratchDir("sherd_capture_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  json ReadJson(const fs::path& p) {
    const auto b = ReadFileBytes(p);
    return json::parse(b.begin(), b.end());
  }
  fs::path dir_;
};

TEST_F(Capture, WritesASessionWithGroundTruth) {
  CaptureOptions o;
  o.object = "builtin:sphere";
  o.out = dir_ / "s";
  o.angle_deg = 30;
  o.save_raw = true;
  const json s = CaptureView(o).ToJson();
  const json disk = ReadJson(o.out / "session.json");
  EXPECT_EQ(disk, s);
  EXPECT_EQ(s["format"], "sherd-session/1");
  ASSERT_EQ(s["views"].size(), 1u);
  const json& v = s["views"][0];
  for (const char* k : {"index", "angle_deg", "camera", "file", "points", "status"}) EXPECT_TRUE(v.contains(k)) << k;
  EXPECT_NEAR(v["angle_deg"].get<double>(), 30, 0.01);
  // The calibration is the rig's true one and reads back.
  const Calibration cal = ReadCalibration(o.out / "calibration.json");
  EXPECT_EQ(cal.cameras[0].intrinsics.width, 1280);
  // Raw frames: one per pattern, camera-sized, listed in the manifest.
  const json manifest = ReadJson(o.out / "raw/000/patterns.json");
  ASSERT_EQ(manifest["frames"].size(), 38u);
  EXPECT_EQ(manifest["bits"], 8);
  for (const auto& f : manifest["frames"]) {
    const cv::Mat img = ReadImage(o.out / "raw/000" / f.get<std::string>());
    EXPECT_EQ(img.cols, 1280);
    EXPECT_EQ(img.rows, 1024);
  }
  // The truth: points put into the object frame lie on the sphere (centre (0,0,40), r 40).
  const json& gt = s["ground_truth"]["views"][0];
  const Rigid3d object_from_camera = TransformFromJson(gt["camera_from_object"], "truth").inverse();
  const PlyData truth = ReadPly(o.out / gt["points_file"].get<std::string>());
  ASSERT_GT(truth.cloud.size(), 50000u);
  EXPECT_EQ(truth.cloud.size(), gt["object_pixels"].get<std::size_t>());
  double worst = 0;
  for (const auto& p : truth.cloud.positions)
    worst = std::max(worst, std::abs((object_from_camera * p.cast<double>() - Eigen::Vector3d(0, 0, 40)).norm() - 40));
  EXPECT_LT(worst, 1e-3);  // float storage at 400 mm
  const cv::Mat map = ReadImage(o.out / gt["pointmap_file"].get<std::string>());
  EXPECT_EQ(map.type(), CV_32FC3);
  // The decoded view: its points on the sphere lie on it, the rest on the platter.
  EXPECT_EQ(v["status"], "decoded");
  const PlyData view = ReadPly(o.out / v["file"].get<std::string>());
  EXPECT_EQ(view.cloud.size(), v["points"].get<std::size_t>());
  ASSERT_TRUE(view.cloud.HasNormals());
  long on_sphere = 0;
  double sum2 = 0;
  for (const auto& p : view.cloud.positions) {
    const Eigen::Vector3d q = object_from_camera * p.cast<double>();
    if (q.z() < 1) {
      EXPECT_LT(std::abs(q.z()), 0.6);  // the platter
      continue;
    }
    const double e = (q - Eigen::Vector3d(0, 0, 40)).norm() - 40;
    sum2 += e * e;
    ++on_sphere;
  }
  EXPECT_GT(on_sphere, 0.9 * truth.cloud.size());
  EXPECT_LT(std::sqrt(sum2 / on_sphere), 0.05);
  // No temporary files are left behind.
  for (const auto& e : fs::recursive_directory_iterator(o.out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

// A colour camera ([camera] colour = true): the white and black frames keep their colour and
// each point its hue, red, green and blue each near the amphora's paint; the raw white frame
// is a colour file, so `sherd decode` finds the hue again.
TEST_F(Capture, AColourCameraGivesThePaintsColours) {
  CaptureOptions o;
  o.rig.camera.colour = true;
  o.rig.camera.exposure_us = 10000;  // the clay's red would clip at the default exposure
  o.object = "builtin:amphora";
  o.out = dir_ / "s";
  o.save_raw = true;
  const json s = CaptureView(o).ToJson();
  const json& gt = s["ground_truth"]["views"][0];
  const Rigid3d object_from_camera = TransformFromJson(gt["camera_from_object"], "truth").inverse();
  const PointCloud view = ReadPly(o.out / s["views"][0]["file"].get<std::string>()).cloud;
  std::vector<Eigen::Vector3f> in_object;
  for (const auto& p : view.positions) in_object.push_back((object_from_camera * p.cast<double>()).cast<float>());
  const TriangleMesh truth = ReadMesh(o.out / "truth" / "object.ply");
  const char* names[3] = {"red", "green", "blue"};
  for (int c = 0; c < 3; ++c)
    sherd::testing::ExpectTrueColours(sherd::testing::MeasureColours(in_object, view.colors, truth, c), names[c], 0.25);
  const json manifest = ReadJson(o.out / "raw/000/patterns.json");
  int colour_files = 0;
  for (const auto& f : manifest["frames"]) colour_files += ReadImage(o.out / "raw/000" / f.get<std::string>()).channels() == 3;
  EXPECT_EQ(colour_files, 2) << "the white and the black frame";
}

TEST_F(Capture, RefusesToOverwriteASession) {
  CaptureOptions o;
  o.object = "builtin:sphere";
  o.out = dir_ / "s";
  fs::create_directories(o.out);
  std::ofstream(o.out / "session.json") << "{}";
  EXPECT_THROW(CaptureView(o), InputError);
}

TEST_F(Capture, ProjectsAFolderOfPngPatterns) {
  fs::create_directories(dir_ / "pat");
  for (int k = 0; k < 3; ++k) WriteImage(dir_ / "pat" / ("p" + std::to_string(k) + ".png"), cv::Mat(800, 1280, CV_8U, cv::Scalar(100 * k)));
  CaptureOptions o;
  o.object = "builtin:plane";
  o.out = dir_ / "s";
  o.patterns_dir = dir_ / "pat";
  const json s = CaptureView(o).ToJson();
  EXPECT_EQ(s["patterns"]["count"], 3);
  EXPECT_EQ(s["views"][0]["status"], "raw");  // a foreign sequence is kept raw, not decoded
  const cv::Mat dark = ReadImage(o.out / "raw/000/00.png"), bright = ReadImage(o.out / "raw/000/02.png");
  EXPECT_GT(cv::mean(bright)[0], cv::mean(dark)[0] + 20);
  // A pattern of the wrong size is named.
  WriteImage(dir_ / "pat" / "p3.png", cv::Mat(10, 10, CV_8U, cv::Scalar(0)));
  o.out = dir_ / "s2";
  try {
    CaptureView(o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("p3.png"), std::string::npos) << e.what();
  }
}

TEST_F(Capture, CommandLine) {
  const std::string exe = SHERD_SCAN_EXE;
  auto r = RunCommand(exe + " capture --rig sim --object builtin:sphere --out " + (dir_ / "a").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "a" / "session.json"));
  r = RunCommand(exe + " capture --rig sim --object builtin:sphere --out " + (dir_ / "a").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("already exists"), std::string::npos) << r.output;
  r = RunCommand(exe + " capture --rig sim --object builtin:teapot --out " + (dir_ / "b").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("unknown object 'builtin:teapot'"), std::string::npos) << r.output;
  r = RunCommand(exe + " capture --rig v4l2 --out " + (dir_ / "c").string());
  EXPECT_EQ(r.status, 2) << r.output;
  r = RunCommand(exe + " capture --object builtin:sphere");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
  r = RunCommand(exe + " devices");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("camera sim0: 1280x1024"), std::string::npos) << r.output;
  r = RunCommand(exe + " capture --help");
  EXPECT_EQ(r.status, 0);
  r = RunCommand(exe + " frobnicate");
  EXPECT_EQ(r.status, 2);
  std::ofstream(dir_ / "bad.toml") << "[sim]\nobject = \"builtin:sphere\"\n\n[sim.camera]\nbitz = 8\n";
  r = RunCommand(exe + " capture --rig " + (dir_ / "bad.toml").string() + " --out " + (dir_ / "d").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bad.toml:5: sim.camera.bitz"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "d")) << "a bad configuration is refused before anything is written";
}

}  // namespace
}  // namespace sherd
