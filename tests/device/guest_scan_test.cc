// SPDX-License-Identifier: GPL-3.0-or-later
// A whole scan on real kernel devices: vivid as the camera, bochs (qemu's VGA) as the KMS
// projector, gpio-sim as the turntable's wiring with a thread playing the mechanics. It runs
// the same Scan() as the virtual rig (tests/device/scan_test.cc); only the backends differ.
// Runs inside the test kernel (tests/kernel/run.sh); skips, with the reason, elsewhere.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/sl/calibration.h"
#include "device/rig_config.h"
#include "device/scan.h"
#include "drivers/kms/kms_projector.h"
#include "drivers/v4l2/v4l2_camera.h"
#include "tests/drivers/gpio_sim.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using namespace sherd::test;

std::string VividNode() {
  for (const auto& d : v4l2::ListDevices())
    if (d.driver == "vivid" && d.capture) return d.path;
  return "";
}

// A plausible calibration for this rig's sizes: what decoding needs to run, not a measured one.
// The camera is vivid's smallest webcam size (320 x 180): every view is decoded on the emulated CPU.
Calibration GuestCalibration(const ProjectorInfo& proj) {
  Calibration c;
  CameraCalibration cam;
  cam.intrinsics.width = 320;
  cam.intrinsics.height = 180;
  cam.intrinsics.fx = cam.intrinsics.fy = 400;
  cam.intrinsics.cx = 160;
  cam.intrinsics.cy = 90;
  cam.camera_from_projector = Rigid3d(Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitY()));
  cam.camera_from_projector.translation() = Eigen::Vector3d(-120, 0, 20);
  cam.camera_from_turntable = Rigid3d::Identity();
  cam.camera_from_turntable.translation() = Eigen::Vector3d(0, 60, 400);
  c.cameras.push_back(cam);
  c.projector.width = proj.width;
  c.projector.height = proj.height;
  c.projector.fx = c.projector.fy = 1.5 * proj.width;
  c.projector.cx = proj.width / 2.0;
  c.projector.cy = proj.height / 2.0;
  c.steps_per_turn = kTurn;
  return c;
}

TEST(GuestScan, ARealRigScansThroughTheSameCodeAsTheVirtualRig) {
  const std::string node = VividNode();
  if (node.empty()) GTEST_SKIP() << "no vivid capture node; runs in tests/kernel/run.sh";
  if (!fs::exists("/dev/dri/card0")) GTEST_SKIP() << "no /dev/dri/card0; runs in tests/kernel/run.sh";
  SimChip chip;
  if (!chip.ok()) GTEST_SKIP() << "no gpio-sim; runs in tests/kernel/run.sh";
  Mechanics platter(chip, kTurn - 30);

  const fs::path dir = fs::temp_directory_path() / "guest_scan";
  fs::remove_all(dir);
  fs::create_directories(dir);
  ProjectorInfo proj;
  {
    auto p = kms::OpenProjector({});
    proj = p->Info();
  }
  WriteCalibration(dir / "calibration.json", GuestCalibration(proj));
  std::ofstream(dir / "rig.toml") << "name = \"guest rig\"\ncalibration = \"calibration.json\"\n\n"
                                  << "[camera]\nbackend = \"v4l2\"\ndevice = \"" << node << "\"\n"
                                  << "pixel_format = \"GREY\"\nwidth = 320\nheight = 180\nfps = 25\nexposure_us = 10000\n\n"
                                  << "[projector]\nbackend = \"kms\"\n\n"
                                  << "[turntable]\nbackend = \"gpio\"\ngpio_chip = \"" << chip.chip() << "\"\n"
                                  << "step_line = 0\ndir_line = 1\nenable_line = 2\nhome_line = 3\n"
                                  << "steps_per_rev = 200\nmicrostepping = 1\ngear_ratio = 2.0\n"
                                  << "speed_deg_s = 45.0\naccel_deg_s2 = 45.0\nhome_speed_deg_s = 45.0\nsettle_ms = 0.0\n"
                                  << "home_timeout_s = 30.0\n\n"
                                  << "[patterns]\nphase_steps = 4\n\n[scan]\nviews = 2\n";
  ScanOptions o;
  o.rig = LoadRigConfig((dir / "rig.toml").string());
  o.out = dir / "session";
  nlohmann::json session;
  try {
    session = Scan(o).ToJson();
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  EXPECT_EQ(session["status"], "complete") << session.dump(1);
  ASSERT_EQ(session["views"].size(), 2u) << session.dump(1);
  EXPECT_TRUE(fs::exists(o.out / "views" / "000.ply"));
  EXPECT_TRUE(fs::exists(o.out / "views" / "001.ply"));
  EXPECT_TRUE(session["ground_truth"].is_null()) << "a real rig has no ground truth";
  // The platter really turned: homed from 30 steps short, then to the second view at 180 degrees.
  EXPECT_EQ(platter.position() % kTurn, kTurn / 2);
  EXPECT_TRUE(session["rig"]["camera_warnings"].dump().find("no exposure control") != std::string::npos)
      << session["rig"].dump(1);
}

}  // namespace
}  // namespace sherd
