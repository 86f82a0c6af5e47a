// SPDX-License-Identifier: GPL-3.0-or-later
// The GPIO turntable against the kernel's gpio-sim: a simulated chip whose outputs can be
// read back and whose inputs can be driven, through sysfs. A thread of this test plays
// the mechanics: it counts the STEP pulses the backend sends (with DIR for the sign),
// turns a virtual platter by them, and closes the home switch when the platter is at home.
// Runs inside the test kernel (tests/kernel/run.sh); skips, with the reason, elsewhere.
#include "drivers/builtin_backends.h"
#include "drivers/gpio/gpio_turntable.h"

#include <gpiod.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <numbers>
#include <thread>

#include "tests/drivers/fault_util.h"
#include "tests/drivers/gpio_sim.h"

namespace sherd::gpio {
namespace {

using namespace sherd::test;

GpioTurntableParams Params(const SimChip& chip) {
  GpioTurntableParams p;
  p.chip = chip.chip();
  p.step_line = kStep;
  p.dir_line = kDir;
  p.enable_line = kEnable;
  p.home_line = kHome;
  p.steps_per_turn = kTurn;
  p.speed_deg_s = 45;     // 50 steps/s: 10 ms pulses, wide enough for the mechanics thread
  p.accel_deg_s2 = 45;    // ramps over 25 steps
  p.home_speed_deg_s = 45;
  p.settle_ms = 0;
  p.home_tolerance_steps = 6;
  return p;
}

double Deg(double d) { return d * std::numbers::pi / 180; }

#define REQUIRE_GPIO_SIM(chip) \
  SimChip chip;                \
  if (!chip.ok()) GTEST_SKIP() << "no gpio-sim (configfs " << kConfigfs << "); runs in tests/kernel/run.sh"

using sherd::testing::KindOf;

TEST(GpioTurntable, HomesAndMovesByCountedSteps) {
  REQUIRE_GPIO_SIM(chip);
  Mechanics platter(chip, kTurn - 40);
  auto tt = OpenTurntable(Params(chip));
  EXPECT_EQ(chip.Value(kEnable), 1) << "the motor starts disabled (!ENABLE high)";
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(platter.realtime()) << "the mechanics thread needs SCHED_FIFO to see every pulse";
  tt->Home(std::chrono::milliseconds(5000));
  EXPECT_TRUE(tt->Status().homed);
  EXPECT_EQ(platter.position() % kTurn, 0) << "homing stops at the switch";
  // 40 pulses to the switch; the switch's event may come a step late, and then the
  // backend steps back to where it closed.
  EXPECT_EQ(platter.pulses() % 2, 0);
  EXPECT_LE(platter.pulses(), 44);
  EXPECT_EQ(chip.Value(kEnable), 0) << "enabled while homed";

  const long homing = platter.pulses();
  platter.ClearEdges();
  tt->MoveTo(Deg(90));
  EXPECT_EQ(platter.position() % kTurn, 100);
  EXPECT_EQ(chip.Value(kDir), 1);
  EXPECT_NEAR(tt->Status().angle_rad, Deg(90), 1e-9);
  // The pulses follow the trapezoid: slow at both ends, 100 steps/s in the middle.
  const auto e = platter.Edges();
  ASSERT_EQ(e.size(), 100u);
  auto gap = [&](std::size_t i) { return std::chrono::duration<double>(e[i + 1] - e[i]).count(); };
  // One pulse made late by a busy host lengthens one gap, so the cruise is read as a median.
  std::vector<double> cruise;
  for (std::size_t i = 40; i < 60; ++i) cruise.push_back(gap(i));
  std::nth_element(cruise.begin(), cruise.begin() + 10, cruise.end());
  const double mid = cruise[10];
  EXPECT_GT(gap(0), 3 * mid);
  EXPECT_GT(gap(98), 3 * mid);
  EXPECT_NEAR(mid, 0.020, 0.008);
  const StepTiming t = tt->LastMoveTiming();
  EXPECT_EQ(t.steps, 100);
  std::printf("step timing: %ld pulses, late by %.1f us on average, %.1f us at most, jitter %.1f us, the move "
              "slipped %.1f us (%s)\n", t.steps, t.mean_late_us, t.max_late_us, t.stddev_us, t.slipped_us,
              t.realtime ? "SCHED_FIFO" : "not real-time");
  // A pulse later than its slack (a tenth of its interval: 1-5 ms here) shifts the rest.
  if (t.max_late_us > 5000) {
    EXPECT_GT(t.slipped_us, 0) << "a late pulse shifts the rest of the move";
  }
  EXPECT_LE(t.slipped_us, t.steps * t.mean_late_us + 1e-6);
  RecordProperty("step_late_mean_us", std::to_string(t.mean_late_us));
  RecordProperty("step_late_max_us", std::to_string(t.max_late_us));
  RecordProperty("step_jitter_us", std::to_string(t.stddev_us));

  // 350 degrees is closer backwards, through home: the switch closes where it should.
  tt->MoveTo(Deg(350));
  EXPECT_EQ(chip.Value(kDir), 0);
  EXPECT_EQ((platter.position() % kTurn + kTurn) % kTurn, 389);
  EXPECT_EQ(platter.pulses(), homing + 100 + 111);
  tt->Release();
  EXPECT_EQ(chip.Value(kEnable), 1);
  EXPECT_FALSE(tt->Status().homed);
  EXPECT_EQ(KindOf([&] { tt->MoveTo(0); }), FaultKind::kNotConfigured);
}

TEST(GpioTurntable, StartingOnTheSwitchStepsOffAndFindsItsEdge) {
  REQUIRE_GPIO_SIM(chip);
  Mechanics platter(chip, 1);  // inside the switch's width
  auto tt = OpenTurntable(Params(chip));
  tt->Home(std::chrono::milliseconds(10000));
  EXPECT_EQ(platter.position(), kTurn) << "one turn round to the switch's leading edge";
  EXPECT_EQ(tt->Status().steps, 0);
}

TEST(GpioTurntable, AHomeNeverSeenIsAFault) {
  REQUIRE_GPIO_SIM(chip);
  Mechanics platter(chip, 100);
  platter.BreakSwitch();
  GpioTurntableParams p = Params(chip);
  auto tt = OpenTurntable(p);
  std::string what;
  EXPECT_EQ(KindOf([&] { tt->Home(std::chrono::milliseconds(20000)); }, &what), FaultKind::kHomeNotFound);
  EXPECT_NE(what.find("no home switch in 440 steps"), std::string::npos) << what;
  EXPECT_EQ(platter.pulses(), 440);
  EXPECT_EQ(KindOf([&] { tt->Home(std::chrono::milliseconds(200)); }, &what), FaultKind::kHomeNotFound);
  EXPECT_NE(what.find("within 200 ms"), std::string::npos) << what;
  EXPECT_FALSE(tt->Status().homed);
}

TEST(GpioTurntable, LostStepsAreAStallFoundAtHome) {
  REQUIRE_GPIO_SIM(chip);
  Mechanics platter(chip, kTurn - 10);
  auto tt = OpenTurntable(Params(chip));
  tt->Home(std::chrono::milliseconds(5000));
  tt->MoveTo(Deg(180));
  platter.Slip(20);  // the motor skips 20 steps of the next move
  tt->MoveTo(Deg(270));
  EXPECT_EQ(platter.position() % kTurn, 280);
  std::string what;
  // On to 45 degrees, forwards through home by the count; the platter is 20 steps short
  // when the count passes home, so the switch has not closed.
  EXPECT_EQ(KindOf([&] { tt->MoveTo(Deg(45)); }, &what), FaultKind::kStall);
  EXPECT_NE(what.find("passed home (step 0) without the switch closing"), std::string::npos) << what;
  EXPECT_NE(what.find(chip.chip()), std::string::npos) << what;
  EXPECT_FALSE(tt->Status().homed);
  EXPECT_EQ(KindOf([&] { tt->MoveTo(Deg(90)); }), FaultKind::kNotConfigured);
  tt->Home(std::chrono::milliseconds(5000));  // and homing again recovers
  EXPECT_EQ(platter.position() % kTurn, 0);
}

TEST(GpioTurntable, APlatterTurnedByHandIsAStallWhereTheSwitchCloses) {
  REQUIRE_GPIO_SIM(chip);
  Mechanics platter(chip, kTurn - 10);
  auto tt = OpenTurntable(Params(chip));
  tt->Home(std::chrono::milliseconds(5000));
  tt->MoveTo(Deg(180));
  platter.Nudge(150);  // someone turns the platter on by 150 steps
  std::string what;
  // Forward to 0 (the shorter way round from 200): the switch closes 150 steps early.
  EXPECT_EQ(KindOf([&] { tt->MoveTo(Deg(0)); }, &what), FaultKind::kStall);
  // At step 250 by the count; gpio-sim raises its interrupt through irq_work, which this
  // guest may run a timer tick late, so its timestamp can fall after the next pulse.
  const auto at = what.find("the home switch closed at step ");
  ASSERT_NE(at, std::string::npos) << what;
  EXPECT_NEAR(std::stol(what.substr(at + 31)), 250, 1) << what;
  EXPECT_NE(what.find(" of 400, not within 6 of home"), std::string::npos) << what;
  EXPECT_FALSE(tt->Status().homed);
}

TEST(GpioTurntable, MicrostepLinesAreSetForTheDriverChip) {
  REQUIRE_GPIO_SIM(chip);
  GpioTurntableParams p = Params(chip);
  p.microstep_lines = {kMs1, kMs1 + 1, kMs1 + 2};
  p.driver = "drv8825";
  p.microstepping = 32;
  auto tt = OpenTurntable(p);
  EXPECT_EQ(chip.Value(kMs1), 1);
  EXPECT_EQ(chip.Value(kMs1 + 1), 0);
  EXPECT_EQ(chip.Value(kMs1 + 2), 1);
}

TEST(GpioTurntable, TheDeviceListNamesTheLines) {
  REQUIRE_GPIO_SIM(chip);
  const std::string text = DescribeHardware();
  EXPECT_NE(text.find(chip.chip() + " ("), std::string::npos) << text;
  EXPECT_NE(text.find("8 lines: 0=STEP 1=DIR 2=ENABLE 3=HOME"), std::string::npos) << text;
}

TEST(GpioTurntable, WiringErrorsNameTheLineAndTheChip) {
  REQUIRE_GPIO_SIM(chip);
  std::string what;
  GpioTurntableParams p = Params(chip);
  p.home_line = 99;
  EXPECT_EQ(KindOf([&] { OpenTurntable(p); }, &what), FaultKind::kNotConfigured);
  EXPECT_NE(what.find("HOME line 99 does not exist (the chip has 8 lines)"), std::string::npos) << what;
  p = Params(chip);
  p.chip = "no-such-chip";
  EXPECT_EQ(KindOf([&] { OpenTurntable(p); }, &what), FaultKind::kDisconnected);
  EXPECT_NE(what.find("GPIO chip 'no-such-chip'"), std::string::npos) << what;
  // Another program holding STEP: busy, said so, and nothing else left requested.
  gpiod_chip* c = gpiod_chip_open_lookup(chip.chip().c_str());
  ASSERT_NE(c, nullptr);
  gpiod_line* step = gpiod_chip_get_line(c, kStep);
  ASSERT_EQ(gpiod_line_request_output(step, "other", 0), 0);
  EXPECT_EQ(KindOf([&] { OpenTurntable(Params(chip)); }, &what), FaultKind::kNotConfigured);
  EXPECT_NE(what.find("STEP line 0: Device or resource busy (another program holds it)"), std::string::npos) << what;
  gpiod_chip_close(c);
  EXPECT_NO_THROW(OpenTurntable(Params(chip)));
}

}  // namespace
}  // namespace sherd::gpio
