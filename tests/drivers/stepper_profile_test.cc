// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/gpio/stepper_profile.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/base/error.h"

namespace sherd::gpio {
namespace {

TEST(StepperProfile, TrapezoidAcceleratesCruisesAndBrakes) {
  const double v = 1000, a = 4000;  // ramps over v^2 / 2a = 125 steps
  const auto t = StepTimes(1000, v, a);
  ASSERT_EQ(t.size(), 1000u);
  for (std::size_t i = 1; i < t.size(); ++i) ASSERT_GT(t[i], t[i - 1]) << i;
  EXPECT_NEAR(t[0], std::sqrt(2.0 / a), 1e-12);
  EXPECT_NEAR(t[124], v / a, 1e-9);                              // end of the ramp
  EXPECT_NEAR(t[600] - t[500], 100 / v, 1e-9);                   // cruising at v
  EXPECT_NEAR(t.back(), v / a + (1000 - 2 * 125) / v + v / a, 1e-9);  // ramp + cruise + ramp
  EXPECT_GT(t[1] - t[0], t[2] - t[1]);                           // speeding up
  EXPECT_GT(t[999] - t[998], t[998] - t[997]);                   // slowing down
}

TEST(StepperProfile, ShortMovesAreTriangles) {
  const double v = 1000, a = 4000;
  const auto t = StepTimes(100, v, a);  // needs 250 steps to reach v
  ASSERT_EQ(t.size(), 100u);
  const double peak = std::sqrt(a * 100);  // reached at the midpoint
  EXPECT_LT(peak, v);
  EXPECT_NEAR(t.back(), 2 * peak / a, 1e-9);
  double min_gap = 1e9;
  for (std::size_t i = 1; i < t.size(); ++i) min_gap = std::min(min_gap, t[i] - t[i - 1]);
  EXPECT_GT(min_gap, 1 / v);  // never faster than the cruise speed
  EXPECT_TRUE(StepTimes(0, v, a).empty());
  EXPECT_THROW(StepTimes(10, 0, a), InputError);
  EXPECT_THROW(StepTimes(-1, v, a), InputError);
}

TEST(StepperProfile, MicrostepLevelsFollowTheDatasheets) {
  EXPECT_EQ(MicrostepLevels("a4988", 16), (std::array<int, 3>{1, 1, 1}));
  EXPECT_EQ(MicrostepLevels("a4988", 1), (std::array<int, 3>{0, 0, 0}));
  EXPECT_EQ(MicrostepLevels("drv8825", 32), (std::array<int, 3>{1, 0, 1}));
  EXPECT_EQ(MicrostepLevels("drv8825", 16), (std::array<int, 3>{0, 0, 1}));
  try {
    MicrostepLevels("a4988", 32);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a4988 has no 1/32 microstepping; it has 1/: 1 2 4 8 16"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(MicrostepLevels("l298", 1), InputError);
}

TEST(StepperProfile, ShortestWayRoundTheCircle) {
  EXPECT_EQ(ShortestSteps(0, 10, 100), 10);
  EXPECT_EQ(ShortestSteps(10, 0, 100), -10);
  EXPECT_EQ(ShortestSteps(95, 5, 100), 10);
  EXPECT_EQ(ShortestSteps(5, 95, 100), -10);
  EXPECT_EQ(ShortestSteps(0, 50, 100), 50);
  EXPECT_EQ(ShortestSteps(30, 30, 100), 0);
}

// A pulse sent late shifts the rest of the move: no later interval is shorter than the
// profile's by more than the slack (catching up is how a stepper loses steps), and a pulse
// late by less than the slack shifts nothing.
TEST(StepperProfile, ALatePulseShiftsTheRestInsteadOfCatchingUp) {
  const auto times = StepTimes(50, 1000, 4000);
  const std::int64_t slack = 20'000;  // 20 us
  StepSchedule s(1'000'000);
  std::vector<std::int64_t> sent;
  for (std::size_t i = 0; i < times.size(); ++i) {
    const std::int64_t due = s.Due(times[i]);
    const std::int64_t late = i == 10 ? 7'000'000 : i == 30 ? 250'000 : 2'000;  // 7 ms, 0.25 ms, 2 us
    sent.push_back(due + late);
    s.Sent(due, sent.back(), slack);
  }
  for (std::size_t i = 1; i < times.size(); ++i) {
    const double profile = times[i] - times[i - 1], played = double(sent[i] - sent[i - 1]) * 1e-9;
    EXPECT_GE(played, profile - 1e-9 * double(slack) - 1e-9) << "pulse " << i << " catches up";
    EXPECT_LE(played, profile + (i == 10 ? 7.001e-3 : i == 30 ? 0.251e-3 : 3e-6)) << "pulse " << i;
  }
  EXPECT_EQ(s.shift_ns(), 7'000'000 - slack + 250'000 - slack);
  // A pulse on time, or early (as a sleep never is), leaves the schedule as it was.
  StepSchedule on_time(0);
  on_time.Sent(on_time.Due(0.5), on_time.Due(0.5) - 10);
  on_time.Sent(on_time.Due(0.6), on_time.Due(0.6) + 5, 10);
  EXPECT_EQ(on_time.shift_ns(), 0);
  EXPECT_EQ(on_time.Due(1.0), 1'000'000'000);
}

}  // namespace
}  // namespace sherd::gpio
