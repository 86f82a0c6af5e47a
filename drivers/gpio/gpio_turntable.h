// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A stepper turntable on GPIO lines ("gpio" backend, libgpiod 1.6): STEP, DIR and ENABLE
// outputs to a step/dir driver chip (A4988, DRV8825, TMC2208 ...), optional microstep
// select lines, and a home switch input read through edge events.
//
// There is no encoder, so the home switch is the truth about where the platter is: homing
// defines step 0 at the switch's edge, and every later move that passes step 0 must see
// the switch there (within `home_tolerance_steps`). A switch seen elsewhere, or not seen
// when passed, is a stall (missed steps): the platter is no longer where the count says.
//
// Pulses are timed against CLOCK_MONOTONIC with absolute sleeps on a thread that asks for
// SCHED_FIFO, so a late wake-up delays one pulse, never the rest of the move.

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "drivers/devices.h"

namespace sherd::gpio {

struct GpioTurntableParams {
  std::string chip = "gpiochip0";  // name, path or label (gpiod_chip_open_lookup)
  int step_line = -1, dir_line = -1, enable_line = -1, home_line = -1;
  std::vector<int> microstep_lines;  // MS1..MS3, empty when set by switches on the board
  std::string driver = "a4988";      // the chip, for the microstep levels
  long steps_per_turn = 200 * 16 * 9;
  int microstepping = 16;
  double speed_deg_s = 60, accel_deg_s2 = 120;
  double home_speed_deg_s = 15;
  double settle_ms = 150;
  double pulse_us = 0;      // STEP high time; 0: half the step period (slow moves get wide pulses)
  bool dir_invert = false;  // DIR high turns the platter backwards
  bool enable_active_low = true;  // A4988/DRV8825 !ENABLE
  bool home_active_low = true;    // a switch to ground with a pull-up
  long home_tolerance_steps = 0;  // 0: 1 % of a turn
  static GpioTurntableParams FromJson(const nlohmann::json& j);
  void Check() const;
};

// What the pulses of the last move actually did against their schedule.
struct StepTiming {
  long steps = 0;
  double mean_late_us = 0;  // how late a pulse went out, on average
  double max_late_us = 0;
  double stddev_us = 0;     // jitter of the lateness
  double slipped_us = 0;    // how far the late pulses shifted the rest of the move
  bool realtime = false;    // the step thread got SCHED_FIFO
};

class GpioTurntable : public Turntable {
 public:
  virtual StepTiming LastMoveTiming() const = 0;
};

std::unique_ptr<GpioTurntable> OpenTurntable(const GpioTurntableParams& params);
void RegisterBackend();
// What `sherd-scan devices` prints of this backend: the hardware it finds here.
std::string Describe();

struct ChipInfo {
  std::string name, label;
  std::vector<std::string> line_names;  // "" for unnamed lines
};
// The GPIO chips under /dev, with their line names, for `sherd-scan devices`.
std::vector<ChipInfo> ListChips();

}  // namespace sherd::gpio
