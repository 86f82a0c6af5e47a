// SPDX-License-Identifier: GPL-3.0-or-later
// `sherd decode` gives the device's cloud from the saved raw images, and names what is
// wrong with a damaged capture.
#include "host/cli/decode.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include "common/base/file_util.h"
#include "common/io/ply.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using sherd::testing::RunCommand;

class Decode : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Unique per process: CTest runs each test of the suite as its own process, in parallel.
    dir_ = sherd::testing::ScratchDir("sherd_decode_test");
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const auto r = RunCommand(std::string(SHERD_SCAN_EXE) + " capture --rig sim --object builtin:sherd --save-raw -q --out " +
                              (dir_ / "s").string());
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string Bytes(const fs::path& p) {
    const auto b = ReadFileBytes(p);
    return std::string(b.begin(), b.end());
  }
  static fs::path dir_;
};
fs::path Decode::dir_;

TEST_F(Decode, HostGivesTheDevicesCloud) {
  const fs::path out = dir_ / "host.ply";
  const auto r = RunCommand(std::string(SHERD_SHERD_EXE) + " decode " + (dir_ / "s/raw/000").string() + " --calibration " +
                            (dir_ / "s/calibration.json").string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(Bytes(out), Bytes(dir_ / "s/views/000.ply"));
  EXPECT_GT(Bytes(out).size(), 100000u);
}

// A colour camera's white frame: the points take its hue, their albedo staying the grey
// one. The capture's white frame (its brightest) is tinted red 1.2, green 1, blue 0.6.
TEST_F(Decode, AColourWhiteFrameGivesThePointsTheirHue) {
  const fs::path raw = dir_ / "colour";
  fs::remove_all(raw);
  fs::copy(dir_ / "s/raw/000", raw);
  fs::path white;
  double brightest = -1;
  for (const auto& e : fs::directory_iterator(raw))
    if (e.path().extension() == ".png") {
      const double m = cv::mean(cv::imread(e.path().string(), cv::IMREAD_UNCHANGED))[0];
      if (m > brightest) brightest = m, white = e.path();
    }
  const cv::Mat grey = cv::imread(white.string(), cv::IMREAD_UNCHANGED);
  std::vector<cv::Mat> bgr = {grey * 0.6, grey * 1.0, grey * 1.2};
  cv::Mat tinted;
  cv::merge(bgr, tinted);
  ASSERT_TRUE(cv::imwrite(white.string(), tinted));
  const fs::path out = dir_ / "colour.ply";
  const auto r = RunCommand(std::string(SHERD_SHERD_EXE) + " decode " + raw.string() + " --calibration " +
                            (dir_ / "s/calibration.json").string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const PointCloud cloud = ReadPly(out).cloud;
  ASSERT_TRUE(cloud.HasColors());
  std::vector<double> red, blue;
  for (const auto& c : cloud.colors)
    if (c[1] > 40 && c[0] < 250) red.push_back(double(c[0]) / c[1]), blue.push_back(double(c[2]) / c[1]);
  ASSERT_GT(red.size(), 10000u);
  std::nth_element(red.begin(), red.begin() + std::ptrdiff_t(red.size() / 2), red.end());
  std::nth_element(blue.begin(), blue.begin() + std::ptrdiff_t(blue.size() / 2), blue.end());
  std::printf("colour white frame: red/green %.3f (1.2), blue/green %.3f (0.6) over %zu points\n",
              red[red.size() / 2], blue[blue.size() / 2], red.size());
  EXPECT_NEAR(red[red.size() / 2], 1.2, 0.03);
  EXPECT_NEAR(blue[blue.size() / 2], 0.6, 0.03);
}

TEST_F(Decode, DamagedCapturesAreNamed) {
  const fs::path raw = dir_ / "damaged";
  fs::remove_all(raw);
  fs::copy(dir_ / "s/raw/000", raw);
  auto run = [&] {
    return RunCommand(std::string(SHERD_SHERD_EXE) + " decode " + raw.string() + " --calibration " +
                      (dir_ / "s/calibration.json").string() + " --out " + (dir_ / "x.ply").string());
  };
  // A truncated frame.
  {
    std::string png = Bytes(raw / "07.png");
    std::ofstream(raw / "07.png", std::ios::binary) << png.substr(0, png.size() / 3);
    const auto r = run();
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("07.png"), std::string::npos) << r.output;
    fs::copy_file(dir_ / "s/raw/000/07.png", raw / "07.png", fs::copy_options::overwrite_existing);
  }
  // A missing frame.
  fs::rename(raw / "12.png", raw / "12.bak");
  auto r = run();
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("12.png"), std::string::npos) << r.output;
  fs::rename(raw / "12.bak", raw / "12.png");
  // A manifest that lies about the sequence.
  std::string manifest = Bytes(raw / "patterns.json");
  const std::string good = manifest;
  manifest.replace(manifest.find("\"phase_steps\": 16"), 17, "\"phase_steps\": 12");
  std::ofstream(raw / "patterns.json") << manifest;
  r = run();
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("patterns.json"), std::string::npos) << r.output;
  std::ofstream(raw / "patterns.json") << good;
  // A calibration of another camera.
  std::string cal = Bytes(dir_ / "s/calibration.json");
  cal.replace(cal.find("\"width\": 1280"), 13, "\"width\": 1920");
  std::ofstream(dir_ / "other.json") << cal;
  r = RunCommand(std::string(SHERD_SHERD_EXE) + " decode " + raw.string() + " --calibration " + (dir_ / "other.json").string() +
                 " --out " + (dir_ / "x.ply").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("1920"), std::string::npos) << r.output;
  // And the good one still decodes.
  EXPECT_EQ(run().status, 0);
  EXPECT_FALSE(fs::exists(dir_ / "x.ply.tmp"));
}

// A rig that projects another sequence: the device decodes it, records its manifest
// (sherd-patterns/2) with the raw frames, and the host decodes those to the same cloud.
TEST_F(Decode, AnotherSequenceDecodesOnTheHostAsOnTheDevice) {
  const fs::path rig = dir_ / "complementary.toml";
  std::ofstream(rig) << "[patterns]\nsequence = \"complementary-gray+phase\"\nphase_steps = 8\n";
  auto r = RunCommand(std::string(SHERD_SCAN_EXE) + " capture --rig " + rig.string() +
                      " --object builtin:sherd --save-raw -q --out " + (dir_ / "c").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string manifest = Bytes(dir_ / "c/raw/000/patterns.json");
  EXPECT_NE(manifest.find("sherd-patterns/2"), std::string::npos);
  EXPECT_EQ(manifest.find("\"white\""), std::string::npos);
  const fs::path out = dir_ / "c.ply";
  r = RunCommand(std::string(SHERD_SHERD_EXE) + " decode " + (dir_ / "c/raw/000").string() + " --calibration " +
                 (dir_ / "c/calibration.json").string() + " --out " + out.string() + " --coords " +
                 (dir_ / "c.tiff").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(Bytes(out), Bytes(dir_ / "c/views/000.ply"));
  EXPECT_GT(Bytes(out).size(), 100000u);
  EXPECT_TRUE(fs::exists(dir_ / "c.tiff"));
  // A bit missing from the manifest is named before any image is read.
  std::string cut = manifest;
  for (auto at = cut.find("\"bit\": 3,"); at != std::string::npos; at = cut.find("\"bit\": 3,"))
    cut.replace(at, 9, "\"bit\": 12,");  // beyond the code's 10 bits: ignored
  std::ofstream(dir_ / "c/raw/000/patterns.json") << cut;
  r = RunCommand(std::string(SHERD_SHERD_EXE) + " decode " + (dir_ / "c/raw/000").string() + " --coords " +
                 (dir_ / "c2.tiff").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("bit 3 of the column code is missing"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace sherd
