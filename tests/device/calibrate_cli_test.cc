// SPDX-License-Identifier: GPL-3.0-or-later
// sherd-scan calibrate refusing what cannot calibrate a rig: each case exits 2 with what is
// wrong and what to do, and leaves no calibration.json behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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
  sherd::testing::CommandResult Calibrate(const std::string& extra) {
    const fs::path rig = dir_ / "rig.toml";
    std::ofstream(rig) << DefaultRigToml() << "as_built_seed = 3\n" << extra;
    return RunCommand(std::string(SHERD_SCAN_EXE) + " calibrate --rig " + rig.string() +
                      " --skip projector --held 6 --platter 4 --out " + (dir_ / "out").string());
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
  const auto r = Calibrate("[sim.faults]\nboard_unseen = true\n");
  ExpectRefused(r, "0 usable board views");
  EXPECT_NE(r.output.find("held_000: only 0 of the board's markers found"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace sherd
