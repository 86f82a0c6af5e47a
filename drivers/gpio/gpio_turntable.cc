// SPDX-License-Identifier: GPL-3.0-or-later
#include "drivers/gpio/gpio_turntable.h"

#include <gpiod.h>
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <set>
#include <sstream>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <numbers>
#include <optional>

#include "common/base/error.h"
#include "drivers/gpio/stepper_profile.h"

namespace sherd::gpio {
namespace {

constexpr const char* kConsumer = "sherd-scan";

void SleepUntilNs(std::int64_t t) {
  timespec ts{time_t(t / 1000000000), long(t % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// Raises the calling thread to SCHED_FIFO for the length of a move, and back.
class RealtimeScope {
 public:
  RealtimeScope() {
    pthread_getschedparam(pthread_self(), &policy_, &param_);
    sched_param rt{};
    rt.sched_priority = std::min(50, sched_get_priority_max(SCHED_FIFO));
    ok_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &rt) == 0;
  }
  ~RealtimeScope() {
    if (ok_) pthread_setschedparam(pthread_self(), policy_, &param_);
  }
  bool ok() const { return ok_; }

 private:
  int policy_ = SCHED_OTHER;
  sched_param param_{};
  bool ok_ = false;
};

class Turntable final : public GpioTurntable {
 public:
  explicit Turntable(GpioTurntableParams p) : p_(std::move(p)) {
    chip_ = gpiod_chip_open_lookup(p_.chip.c_str());
    if (!chip_) throw Fault(FaultKind::kDisconnected, Cat("GPIO chip '", p_.chip, "': ", std::strerror(errno)));
    try {
      step_ = Output(p_.step_line, "STEP", 0);
      dir_ = Output(p_.dir_line, "DIR", 0);
      if (p_.enable_line >= 0) enable_ = Output(p_.enable_line, "ENABLE", EnableLevel(false));
      if (!p_.microstep_lines.empty()) {
        const auto levels = MicrostepLevels(p_.driver, p_.microstepping);
        for (std::size_t i = 0; i < p_.microstep_lines.size(); ++i)
          Output(p_.microstep_lines[i], Cat("MS", i + 1).c_str(), levels[i]);
      }
      home_ = Line(p_.home_line, "HOME");
      const int flags = p_.home_active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
      if (gpiod_line_request_both_edges_events_flags(home_, kConsumer, flags) != 0)
        throw Fault(FaultKind::kIo, Cat("line ", p_.home_line, " (HOME): edge events: ", std::strerror(errno)));
      home_active_ = gpiod_line_get_value(home_) == 1;
    } catch (...) {
      gpiod_chip_close(chip_);  // releases every line requested so far
      throw;
    }
  }
  ~Turntable() override {
    if (enable_) gpiod_line_set_value(enable_, EnableLevel(false));  // motor off; no throwing here
    gpiod_chip_close(chip_);
  }

  std::string Id() const override { return "turntable " + p_.chip; }

  void Home(std::chrono::milliseconds timeout) override {
    homed_ = false;
    Enable(true);
    const std::int64_t deadline = MonotonicNs() + std::int64_t(timeout.count()) * 1000000;
    const double speed = p_.home_speed_deg_s / 360 * double(p_.steps_per_turn);
    Drain();
    // Sitting on the switch: step off it first so its edge can be found from one side.
    if (home_active_) {
      Walk(+1, speed, p_.steps_per_turn / 4, deadline, /*until_active=*/false);
      if (home_active_) throw Fault(FaultKind::kHomeNotFound, "the home switch stays closed over a quarter turn: stuck or miswired");
    }
    const long limit = p_.steps_per_turn + p_.steps_per_turn / 10;
    bool found = false;
    const long walked = Walk(+1, speed, limit, deadline, /*until_active=*/true, &found);
    if (!found)
      throw Fault(FaultKind::kHomeNotFound,
                  Cat(MonotonicNs() >= deadline ? Cat("no home switch within ", timeout.count(), " ms")
                                          : Cat("no home switch in ", walked, " steps (1.1 turns)"),
                      " on line ", p_.home_line));
    position_ = 0;
    homed_ = true;
    Settle();
  }

  void MoveTo(double angle_rad) override {
    if (!homed_) throw Fault(FaultKind::kNotConfigured, "MoveTo before Home (or after a stall or Release)");
    const double turns = angle_rad / (2 * std::numbers::pi);
    const long target = std::lround((turns - std::floor(turns)) * double(p_.steps_per_turn)) % p_.steps_per_turn;
    const long d = ShortestSteps(position_, target, p_.steps_per_turn);
    if (d == 0) return;
    Enable(true);
    Run(d);
    Settle();
  }

  TurntableStatus Status() const override {
    TurntableStatus s;
    s.homed = homed_;
    s.steps = position_;
    s.angle_rad = 2 * std::numbers::pi * double(position_) / double(p_.steps_per_turn);
    return s;
  }

  void Release() override {
    Enable(false);
    homed_ = false;  // the platter can be turned by hand now: the count means nothing
  }

  StepTiming LastMoveTiming() const override { return timing_; }

 private:
  DeviceFault Fault(FaultKind kind, const std::string& what) const { return DeviceFault(Id(), kind, what); }

  gpiod_line* Line(int offset, const char* role) {
    const unsigned n = gpiod_chip_num_lines(chip_);
    if (offset < 0 || unsigned(offset) >= n)
      throw Fault(FaultKind::kNotConfigured, Cat(role, " line ", offset, " does not exist (the chip has ", n, " lines)"));
    gpiod_line* l = gpiod_chip_get_line(chip_, unsigned(offset));
    if (!l) throw Fault(FaultKind::kIo, Cat(role, " line ", offset, ": ", std::strerror(errno)));
    return l;
  }

  gpiod_line* Output(int offset, const char* role, int initial) {
    gpiod_line* l = Line(offset, role);
    if (gpiod_line_request_output(l, kConsumer, initial) != 0)
      throw Fault(errno == EBUSY ? FaultKind::kNotConfigured : FaultKind::kIo,
                  Cat(role, " line ", offset, ": ", std::strerror(errno),
                      errno == EBUSY ? " (another program holds it)" : ""));
    return l;
  }

  void Set(gpiod_line* l, int v, const char* role) {
    if (gpiod_line_set_value(l, v) != 0) throw Fault(KindOfErrno(), Cat("setting ", role, ": ", std::strerror(errno)));
  }
  static FaultKind KindOfErrno() { return errno == ENODEV ? FaultKind::kDisconnected : FaultKind::kIo; }

  int EnableLevel(bool on) const { return on != p_.enable_active_low ? 1 : 0; }
  void Enable(bool on) {
    if (enable_) Set(enable_, EnableLevel(on), "ENABLE");
  }

  void Settle() { SleepUntilNs(MonotonicNs() + std::int64_t(p_.settle_ms * 1e6)); }

  // Reads pending edges; the kernel's timestamp of the switch closing (going active), if
  // it did. Events can reach us a step or more after the edge (they go through an IRQ
  // thread), so where the platter was is found from the timestamp, not from when we look.
  std::optional<std::int64_t> Drain() {
    timespec zero{0, 0};
    std::optional<std::int64_t> rising, last;
    while (gpiod_line_event_wait(home_, &zero) == 1) {
      gpiod_line_event ev{};
      if (gpiod_line_event_read(home_, &ev) != 0) throw Fault(KindOfErrno(), Cat("HOME events: ", std::strerror(errno)));
      last = std::int64_t(ev.ts.tv_sec) * 1000000000 + ev.ts.tv_nsec;
      if (ev.event_type == GPIOD_LINE_EVENT_RISING_EDGE && !rising) rising = last;
    }
    if (!last) return std::nullopt;
    // The kernel types an edge by reading the level after the interrupt, which can race
    // the edge itself; so either an edge typed rising, or the level now active after being
    // inactive, is a closing.
    const bool was = home_active_;
    const bool level = gpiod_line_get_value(home_) == 1;
    if (rising || (!was && level)) {
      home_active_ = true;
      return rising ? rising : last;
    }
    home_active_ = level;
    return std::nullopt;
  }

  // The pulses of one move: when each went out, against when it was due.
  struct Pulses {
    explicit Pulses(std::int64_t start_ns) : schedule(start_ns) {}
    StepSchedule schedule;
    std::vector<std::int64_t> sent_ns;
    std::vector<double> late_us;
    // How many pulses had gone out at `t`: the step that closed the switch.
    long CountAt(std::int64_t t) const {
      return long(std::upper_bound(sent_ns.begin(), sent_ns.end(), t) - sent_ns.begin());
    }
  };

  // The pulse at profile time `t`. One later than a tenth of its interval shifts the rest of
  // the move (StepSchedule), and the line stays low at least half as long as it was high
  // whatever the schedule says.
  void Pulse(double t, double interval_s, Pulses* p) {
    const std::int64_t due = p->schedule.Due(t), high_ns = HighNs(interval_s);
    SleepUntilNs(std::max(due, last_fall_ns_ + last_high_ns_ / 2));
    // Stamped before the edge: the switch's event, caused by this step, can never precede it.
    const std::int64_t now = MonotonicNs();
    Set(step_, 1, "STEP");
    p->schedule.Sent(due, now, std::int64_t(interval_s * 1e8));  // a tenth of the interval
    p->sent_ns.push_back(now);
    p->late_us.push_back(double(now - due) / 1000.0);
    SleepUntilNs(now + high_ns);
    Set(step_, 0, "STEP");
    last_fall_ns_ = MonotonicNs();
    last_high_ns_ = high_ns;
  }

  void Direction(int sign) {
    Set(dir_, (sign > 0) != p_.dir_invert ? 1 : 0, "DIR");
    SleepUntilNs(MonotonicNs() + 20000);  // DIR setup before the next STEP edge (200 ns on A4988; margin)
  }

  void Record(const Pulses& p, bool rt) {
    timing_ = {};
    timing_.steps = long(p.late_us.size());
    timing_.realtime = rt;
    timing_.slipped_us = double(p.schedule.shift_ns()) / 1000.0;
    if (p.late_us.empty()) return;
    double sum = 0, sq = 0;
    for (double l : p.late_us) sum += l, sq += l * l, timing_.max_late_us = std::max(timing_.max_late_us, l);
    timing_.mean_late_us = sum / double(p.late_us.size());
    timing_.stddev_us = std::sqrt(std::max(0.0, sq / double(p.late_us.size()) - timing_.mean_late_us * timing_.mean_late_us));
  }

  std::int64_t HighNs(double interval_s) const {
    const double us = p_.pulse_us > 0 ? p_.pulse_us : std::max(2.0, interval_s * 1e6 / 2);
    return std::int64_t(us * 1000);
  }

  // Constant-speed steps (homing) until the switch closes (`until_active`) or opens.
  // Returns the pulses sent; with the switch closed, steps back to the step that closed it
  // and sets *found.
  long Walk(int sign, double speed, long limit, std::int64_t deadline, bool until_active, bool* found = nullptr) {
    RealtimeScope rt;
    Direction(sign);
    Pulses pulses(MonotonicNs() + 100000);
    // No allocation between pulses: room for a turn's steps (a longer walk grows once a turn).
    pulses.sent_ns.reserve(std::size_t(std::min(limit, p_.steps_per_turn)));
    pulses.late_us.reserve(pulses.sent_ns.capacity());
    const double interval = 1.0 / speed;
    std::optional<std::int64_t> closed;
    long i = 0;
    while (i < limit && MonotonicNs() < deadline) {
      Pulse(double(i) * interval, interval, &pulses);
      ++i;
      closed = Drain();
      if (until_active ? closed.has_value() : !home_active_) break;
    }
    Record(pulses, rt.ok());
    if (found) *found = until_active && closed.has_value();
    if (until_active && closed) {
      const long over = i - std::max(1L, pulses.CountAt(*closed));
      if (over > 0) {
        Direction(-sign);
        Pulses back(MonotonicNs() + 100000);
        back.sent_ns.reserve(std::size_t(over));
        back.late_us.reserve(std::size_t(over));
        for (long k = 0; k < over; ++k) Pulse(double(k) * interval, interval, &back);
        Drain();
      }
    }
    return i;
  }

  long Tolerance() const { return p_.home_tolerance_steps > 0 ? p_.home_tolerance_steps : std::max(1L, p_.steps_per_turn / 100); }
  long Wrap(long s) const { return ((s % p_.steps_per_turn) + p_.steps_per_turn) % p_.steps_per_turn; }
  long FromHome(long s) const {
    const long w = Wrap(s);
    return std::min(w, p_.steps_per_turn - w);
  }

  // A profiled move of d steps, checking the home switch wherever it passes home.
  void Run(long d) {
    const int sign = d > 0 ? 1 : -1;
    const double n = double(p_.steps_per_turn);
    const auto times = StepTimes(std::labs(d), p_.speed_deg_s / 360 * n, p_.accel_deg_s2 / 360 * n);
    RealtimeScope rt;
    Direction(sign);
    Drain();
    Pulses pulses(MonotonicNs() + 100000);
    pulses.sent_ns.reserve(times.size());
    pulses.late_us.reserve(times.size());
    const long start = position_, tol = Tolerance();
    bool crossed = false, seen = FromHome(position_) <= tol && home_active_;
    for (std::size_t i = 0; i < times.size(); ++i) {
      const double next = i + 1 < times.size() ? times[i + 1] - times[i] : times[i] - (i ? times[i - 1] : 0);
      Pulse(times[i], next, &pulses);
      position_ += sign;
      if (const auto closed = Drain()) {
        const long at = start + sign * std::max(1L, pulses.CountAt(*closed));
        if (FromHome(at) > tol)
          Stalled(Cat("the home switch closed at step ", Wrap(at), " of ", p_.steps_per_turn, ", not within ", tol,
                      " of home"),
                  pulses, rt.ok());
        seen = true;
      }
      if (Wrap(position_) == 0) crossed = true;
      if (FromHome(position_) > tol) {
        if (crossed && !seen) Stalled("passed home (step 0) without the switch closing", pulses, rt.ok());
        crossed = seen = false;
      }
    }
    position_ = Wrap(position_);
    Record(pulses, rt.ok());
  }

  [[noreturn]] void Stalled(const std::string& what, const Pulses& pulses, bool rt) {
    Record(pulses, rt);
    homed_ = false;
    throw Fault(FaultKind::kStall, what + ": steps were lost; home again");
  }

  GpioTurntableParams p_;
  gpiod_chip* chip_ = nullptr;
  gpiod_line *step_ = nullptr, *dir_ = nullptr, *enable_ = nullptr, *home_ = nullptr;
  bool home_active_ = false, homed_ = false;
  long position_ = 0;
  std::int64_t last_fall_ns_ = 0, last_high_ns_ = 0;
  StepTiming timing_;
};

}  // namespace

GpioTurntableParams GpioTurntableParams::FromJson(const nlohmann::json& j) {
  GpioTurntableParams p;
  if (!j.is_object()) return p;
  p.chip = j.value("gpio_chip", p.chip);
  p.step_line = j.value("step_line", p.step_line);
  p.dir_line = j.value("dir_line", p.dir_line);
  p.enable_line = j.value("enable_line", p.enable_line);
  p.home_line = j.value("home_line", p.home_line);
  p.microstep_lines = j.value("microstep_lines", p.microstep_lines);
  p.driver = j.value("driver", p.driver);
  p.steps_per_turn = j.value("steps_per_turn", p.steps_per_turn);
  p.microstepping = j.value("microstepping", p.microstepping);
  p.speed_deg_s = j.value("speed_deg_s", p.speed_deg_s);
  p.accel_deg_s2 = j.value("accel_deg_s2", p.accel_deg_s2);
  p.home_speed_deg_s = j.value("home_speed_deg_s", p.home_speed_deg_s);
  p.settle_ms = j.value("settle_ms", p.settle_ms);
  p.pulse_us = j.value("pulse_us", p.pulse_us);
  p.dir_invert = j.value("dir_invert", p.dir_invert);
  p.enable_active_low = j.value("enable_active_low", p.enable_active_low);
  p.home_active_low = j.value("home_active_low", p.home_active_low);
  p.home_tolerance_steps = j.value("home_tolerance_steps", p.home_tolerance_steps);
  p.Check();
  return p;
}

void GpioTurntableParams::Check() const {
  SHERD_CHECK_INPUT(!chip.empty(), "turntable gpio_chip must not be empty");
  SHERD_CHECK_INPUT(step_line >= 0 && dir_line >= 0 && home_line >= 0,
                    "the GPIO turntable needs step_line, dir_line and home_line wired");
  SHERD_CHECK_INPUT(microstep_lines.size() <= 3, "at most 3 microstep lines (MS1..MS3)");
  std::vector<int> lines = {step_line, dir_line, enable_line, home_line};
  lines.insert(lines.end(), microstep_lines.begin(), microstep_lines.end());
  std::set<int> used;
  for (const int l : lines) {
    SHERD_CHECK_INPUT(l >= -1, "GPIO line ", l, " is not a line number (-1: not wired)");
    if (l >= 0) SHERD_CHECK_INPUT(used.insert(l).second, "GPIO line ", l, " is wired twice");
  }
  if (!microstep_lines.empty()) (void)MicrostepLevels(driver, microstepping);
  SHERD_CHECK_INPUT(steps_per_turn >= 4, "steps_per_turn must be at least 4");
  SHERD_CHECK_INPUT(speed_deg_s > 0 && accel_deg_s2 > 0 && home_speed_deg_s > 0, "turntable speeds must be positive");
  SHERD_CHECK_INPUT(settle_ms >= 0 && pulse_us >= 0 && home_tolerance_steps >= 0,
                    "settle_ms, pulse_us and home_tolerance_steps must not be negative");
}

std::unique_ptr<GpioTurntable> OpenTurntable(const GpioTurntableParams& params) {
  params.Check();
  return std::make_unique<Turntable>(params);
}

void RegisterBackend() {
  using T = BackendKey::Type;
  RegisterTurntableBackend(
      "gpio",
      [](const nlohmann::json& p, BackendContext&) -> std::unique_ptr<sherd::Turntable> {
        return OpenTurntable(GpioTurntableParams::FromJson(BackendSection(p, "turntable")));
      },
      {{{"gpio_chip", T::kString}, {"step_line", T::kInteger}, {"dir_line", T::kInteger},
        {"enable_line", T::kInteger}, {"home_line", T::kInteger}, {"microstep_lines", T::kIntegerList},
        {"driver", T::kString}, {"enable_active_low", T::kBool}, {"home_active_low", T::kBool},
        {"dir_invert", T::kBool}, {"home_speed_deg_s", T::kNumber}, {"pulse_us", T::kNumber},
        {"home_tolerance_steps", T::kInteger}},
       [](const nlohmann::json& s) { (void)GpioTurntableParams::FromJson(s); }});
}

std::vector<ChipInfo> ListChips() {
  std::vector<ChipInfo> out;
  gpiod_chip_iter* it = gpiod_chip_iter_new();
  if (!it) return out;
  for (gpiod_chip* c = gpiod_chip_iter_next(it); c; c = gpiod_chip_iter_next(it)) {
    ChipInfo info{gpiod_chip_name(c), gpiod_chip_label(c), {}};
    for (unsigned i = 0; i < gpiod_chip_num_lines(c); ++i) {
      gpiod_line* l = gpiod_chip_get_line(c, i);
      const char* name = l ? gpiod_line_name(l) : nullptr;
      info.line_names.push_back(name ? name : "");
    }
    out.push_back(std::move(info));
  }
  gpiod_chip_iter_free(it);
  return out;
}

std::string Describe() {
  std::ostringstream out;
  const auto chips = ListChips();
  out << "GPIO chips:" << (chips.empty() ? " none" : "") << '\n';
  for (const auto& c : chips) {
    out << "  " << c.name << " (" << c.label << "), " << c.line_names.size() << " lines:";
    for (std::size_t i = 0; i < c.line_names.size(); ++i)
      if (!c.line_names[i].empty()) out << ' ' << i << '=' << c.line_names[i];
    out << '\n';
  }
  return out.str();
}

}  // namespace sherd::gpio
