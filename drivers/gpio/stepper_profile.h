// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The motion a stepper turntable makes, as pure functions the GPIO backend plays out
// and tests check: when each step pulse is due under a trapezoidal velocity profile, and
// which logic levels select a microstepping mode on common driver chips.

#include <array>
#include <string>
#include <vector>

namespace sherd::gpio {

// Times (s, from the start of the move) of steps 1..n: accelerate from rest at `accel`
// (steps/s^2) up to `speed` (steps/s), cruise, decelerate symmetrically to rest. Short
// moves never reach `speed` (a triangular profile). Throws InputError on bad arguments.
std::vector<double> StepTimes(long n, double speed, double accel);

// MS1..MS3 levels for 1/`microstepping` on the named chip ("a4988", "drv8825", "tmc2208"
// uses MS1, MS2 only, the third is 0). Throws InputError naming the modes the chip has.
std::array<int, 3> MicrostepLevels(const std::string& chip, int microstepping);

// Shorter signed way from `from` to `to` on a circle of `n` steps, in (-n/2, n/2].
long ShortestSteps(long from, long to, long n);

}  // namespace sherd::gpio
