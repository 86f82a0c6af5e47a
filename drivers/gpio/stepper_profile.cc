// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/gpio/stepper_profile.h"

#include <algorithm>
#include <cmath>

#include "common/base/error.h"

namespace sherd::gpio {

std::vector<double> StepTimes(long n, double speed, double accel) {
  SHERD_CHECK_INPUT(n >= 0, "step count must not be negative");
  SHERD_CHECK_INPUT(speed > 0 && accel > 0 && std::isfinite(speed) && std::isfinite(accel),
                    "step speed and acceleration must be positive");
  // Distance covered while accelerating to `speed`; a move shorter than twice that turns
  // back at its midpoint.
  const double ramp = std::min(speed * speed / (2 * accel), n / 2.0);
  const double peak = std::sqrt(2 * accel * ramp);
  const double t_ramp = peak / accel;
  const double t_cruise = (n - 2 * ramp) / peak;
  std::vector<double> t(std::size_t(std::max(n, 0L)));
  for (long i = 1; i <= n; ++i) {
    const double s = double(i);
    double ti;
    if (s <= ramp)
      ti = std::sqrt(2 * s / accel);  // s = a t^2 / 2
    else if (s <= n - ramp)
      ti = t_ramp + (s - ramp) / peak;
    else  // mirror of the ramp up, measured from the end
      ti = 2 * t_ramp + t_cruise - std::sqrt(std::max(0.0, 2 * (n - s) / accel));
    t[std::size_t(i - 1)] = ti;
  }
  return t;
}

std::array<int, 3> MicrostepLevels(const std::string& chip, int m) {
  struct Mode {
    int divisor;
    std::array<int, 3> levels;
  };
  // From the chips' datasheets (MS1, MS2, MS3; DRV8825 calls them MODE0..2).
  static const std::vector<Mode> a4988 = {{1, {0, 0, 0}}, {2, {1, 0, 0}}, {4, {0, 1, 0}}, {8, {1, 1, 0}}, {16, {1, 1, 1}}};
  static const std::vector<Mode> drv8825 = {{1, {0, 0, 0}},  {2, {1, 0, 0}},  {4, {0, 1, 0}},
                                            {8, {1, 1, 0}},  {16, {0, 0, 1}}, {32, {1, 0, 1}}};
  static const std::vector<Mode> tmc2208 = {{2, {1, 0, 0}}, {4, {0, 1, 0}}, {8, {0, 0, 0}}, {16, {1, 1, 0}}};
  const std::vector<Mode>* modes = chip == "a4988" ? &a4988 : chip == "drv8825" ? &drv8825 : chip == "tmc2208" ? &tmc2208 : nullptr;
  SHERD_CHECK_INPUT(modes != nullptr, "stepper driver '", chip, "' unknown (a4988, drv8825, tmc2208)");
  std::string known;
  for (const Mode& mode : *modes) {
    if (mode.divisor == m) return mode.levels;
    known += Cat(" ", mode.divisor);
  }
  throw InputError(Cat(chip, " has no 1/", m, " microstepping; it has 1/:", known));
}

long ShortestSteps(long from, long to, long n) {
  long d = (to - from) % n;
  if (d < 0) d += n;
  return d > n / 2 ? d - n : d;
}

}  // namespace sherd::gpio
