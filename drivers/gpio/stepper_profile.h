// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The motion a stepper turntable makes, as pure functions the GPIO backend plays out
// and tests check: when each step pulse is due under a trapezoidal velocity profile, and
// which logic levels select a microstepping mode on common driver chips.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sherd::gpio {

// Times (s, from the start of the move) of steps 1..n: accelerate from rest at `accel`
// (steps/s^2) up to `speed` (steps/s), cruise, decelerate symmetrically to rest. Short
// moves never reach `speed` (a triangular profile). Throws InputError on bad arguments.
std::vector<double> StepTimes(long n, double speed, double accel);

// A move's step times played out against a clock. A pulse that goes out later than `slack`
// shifts every later one by the excess, so no interval is shorter than the profile's by more
// than the slack: the motor is never asked to go faster than the profile to catch up, the way
// a stepper loses steps. The slack (a tenth of the next interval, say) keeps a thread's usual
// wake-up latency from stretching the whole move.
class StepSchedule {
 public:
  explicit StepSchedule(std::int64_t start_ns) : start_ns_(start_ns) {}
  // When the pulse at profile time `t` (s from the move's start) is due.
  std::int64_t Due(double t) const { return start_ns_ + std::int64_t(t * 1e9) + shift_ns_; }
  // The pulse due at `due` went out at `sent_ns`.
  void Sent(std::int64_t due, std::int64_t sent_ns, std::int64_t slack_ns = 0) {
    if (sent_ns - due > slack_ns) shift_ns_ += sent_ns - due - slack_ns;
  }
  std::int64_t shift_ns() const { return shift_ns_; }  // how far the move has slipped

 private:
  std::int64_t start_ns_;
  std::int64_t shift_ns_ = 0;
};

// MS1..MS3 levels for 1/`microstepping` on the named chip ("a4988", "drv8825", "tmc2208"
// uses MS1, MS2 only, the third is 0). Throws InputError naming the modes the chip has.
std::array<int, 3> MicrostepLevels(const std::string& chip, int microstepping);

// Shorter signed way from `from` to `to` on a circle of `n` steps, in (-n/2, n/2].
long ShortestSteps(long from, long to, long n);

}  // namespace sherd::gpio
