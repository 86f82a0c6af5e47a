// SPDX-License-Identifier: GPL-3.0-or-later
// sherd-scan calibrate refusing what cannot calibrate a rig: each case exits 2 with what is
// wrong and what to do, and leaves no calibration.json behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/sl/calibration.h"
#include "device/rig_config.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using sherd::testing::RunCommand;

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = sherd::testing::ScratchDir("sherd_calibrate_cli");
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The virtual rig as built from seed 3, with `extra` TOML appended.
  sherd::testing::CommandResult Calibrate(const std::string& extra,
                                          const std::string& options = "--skip camera --platter 4") {
    const fs::path rig = dir_ / "rig.toml";
    std::ofstream(rig) << DefaultRigToml() << "as_built_seed = 3\n" << extra;
    return RunCommand(std::string(SHERD_SCAN_EXE) + " calibrate --rig " + rig.string() + " " + options + " --out " +
                      (dir_ / "out").string());
  }
  void ExpectRefused(const sherd::testing::CommandResult& r, const std::string& says) {
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "out" / "calibration.json"));
  }
  fs::path dir_;
};

TEST_F(CalibrateCli, AMotorOneMicrostepNotchOffIsNamed) {
  ExpectRefused(Calibrate("[sim.as_built]\nsteps_factor = 2\ndirection = 1\n"),
                "the motor takes 57600 steps per turn, not the configured 28800");
}

TEST_F(CalibrateCli, AReversedMotorIsNamed) {
  ExpectRefused(Calibrate("[sim.as_built]\nsteps_factor = 1\ndirection = -1\n"), "the platter turns the wrong way");
}

TEST_F(CalibrateCli, ABoardNeverSeenIsNamed) {
  const auto r = Calibrate("[sim.faults]\nboard_unseen = true\n", "--skip projector,turntable --held 6");
  ExpectRefused(r, "0 usable board views");
  EXPECT_NE(r.output.find("held_000: only 0 of the board's markers found"), std::string::npos) << r.output;
}

// A plain checkerboard, seen whole in every pose, calibrates the camera alone.
TEST_F(CalibrateCli, ACheckerboardCalibratesTheCamera) {
  const auto r = Calibrate("", "--board checkerboard --squares 9x6 --square-mm 18 --skip projector,turntable --held 6");
  ASSERT_EQ(r.status, 0) << r.output;
  const Calibration est = ReadCalibration(dir_ / "out" / "calibration.json");
  const Calibration truth = ReadCalibration(dir_ / "out" / "truth" / "calibration.json");
  const auto& e = est.cameras.at(0).intrinsics;
  const auto& t = truth.cameras.at(0).intrinsics;
  EXPECT_LT(std::abs(e.fx / t.fx - 1), 0.002) << e.fx << " vs " << t.fx;
  EXPECT_LT(std::abs(e.cx - t.cx), 2.0) << e.cx << " vs " << t.cx;
  EXPECT_EQ(est.record["board"]["kind"], "checkerboard");
}

TEST_F(CalibrateCli, ABoardThatCannotBeIsRefused) {
  ExpectRefused(Calibrate("", "--board checkerboard --squares 8x6"), "looks the same turned half round");
}

}  // namespace
}  // namespace sherd
