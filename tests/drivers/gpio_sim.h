// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Test helpers for the kernel's gpio-sim: a simulated chip made through configfs, and a
// thread that plays a turntable's mechanics on it (counts the STEP pulses, signed by DIR,
// turns a virtual platter by them and drives the home switch input through the sim's pull).

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace sherd::test {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
inline const fs::path kConfigfs = "/sys/kernel/config/gpio-sim";
constexpr long kTurn = 400;  // steps per platter turn in these tests
enum Line { kStep = 0, kDir = 1, kEnable = 2, kHome = 3, kMs1 = 4 };

inline void Write(const fs::path& p, const std::string& v) {
  std::ofstream f(p);
  f << v;
  f.flush();
  if (!f) throw std::runtime_error("cannot write " + p.string());
}
inline std::string Read(const fs::path& p) {
  std::ifstream f(p);
  std::string s;
  std::getline(f, s);
  return s;
}

// One gpio-sim chip of 8 named lines, made live through configfs and removed after.
class SimChip {
 public:
  SimChip() {
    if (!fs::exists(kConfigfs)) return;
    dir_ = kConfigfs / ("sherd" + std::to_string(getpid()));
    fs::create_directory(dir_);
    fs::create_directory(dir_ / "bank0");
    Write(dir_ / "bank0" / "num_lines", "8");
    const char* names[] = {"STEP", "DIR", "ENABLE", "HOME", "MS1", "MS2", "MS3", "SPARE"};
    for (int i = 0; i < 8; ++i) {
      const fs::path l = dir_ / "bank0" / ("line" + std::to_string(i));
      fs::create_directory(l);
      Write(l / "name", names[i]);
    }
    Write(dir_ / "live", "1");
    chip_ = Read(dir_ / "bank0" / "chip_name");
    sysfs_ = fs::path("/sys/devices/platform") / Read(dir_ / "dev_name") / chip_;
  }
  ~SimChip() {
    if (dir_.empty()) return;
    std::error_code ec;
    Write(dir_ / "live", "0");
    for (int i = 0; i < 8; ++i) fs::remove(dir_ / "bank0" / ("line" + std::to_string(i)), ec);
    fs::remove(dir_ / "bank0", ec);
    fs::remove(dir_, ec);
  }
  bool ok() const { return !chip_.empty(); }
  const std::string& chip() const { return chip_; }
  fs::path Attr(int line, const char* attr) const { return sysfs_ / ("sim_gpio" + std::to_string(line)) / attr; }
  int Value(int line) const { return std::stoi(Read(Attr(line, "value"))); }

 private:
  fs::path dir_, sysfs_;
  std::string chip_;
};

// The platter: counts rising STEP edges, signed by DIR, and holds the (active-low) home
// switch closed while the platter is within `home_width` steps past home.
class Mechanics {
 public:
  Mechanics(const SimChip& chip, long start) : chip_(chip), position_(start) {
    // The caller (who steps through the backend, at SCHED_FIFO 50) and this thread share one
    // CPU, this one at the higher priority: whenever a pulse is up, this thread runs before
    // it comes down. The pulses are slow (see Params): an emulated CPU's timers can be late.
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(0, &one);
    sched_setaffinity(0, sizeof one, &one);
    step_fd_ = ::open(chip.Attr(kStep, "value").c_str(), O_RDONLY);
    dir_fd_ = ::open(chip.Attr(kDir, "value").c_str(), O_RDONLY);
    SetSwitch(AtHome());
    thread_ = std::thread([this] { Run(); });
  }
  ~Mechanics() {
    stop_ = true;
    thread_.join();
    ::close(step_fd_);
    ::close(dir_fd_);
  }
  long position() const { return position_; }
  long pulses() const { return pulses_; }
  bool realtime() const { return realtime_; }  // the counting thread got SCHED_FIFO
  void Slip(long n) { slip_ = n; }              // the next n pulses move nothing (a stalled motor)
  void BreakSwitch() { switch_broken_ = true; }  // the home switch never closes
  void Nudge(long n) { position_ += n; }         // turned by hand while the motor rests
  std::vector<Clock::time_point> Edges() {
    std::lock_guard lock(mutex_);
    return edges_;
  }
  void ClearEdges() {
    std::lock_guard lock(mutex_);
    edges_.clear();
  }

 private:
  static int ReadFd(int fd) {
    char c = '0';
    return ::pread(fd, &c, 1, 0) == 1 && c == '1';
  }
  bool AtHome() const {
    const long w = ((position_ % kTurn) + kTurn) % kTurn;
    return !switch_broken_ && w < 3;
  }
  void SetSwitch(bool closed) {
    if (closed == closed_) return;
    closed_ = closed;
    Write(chip_.Attr(kHome, "pull"), closed ? "pull-down" : "pull-up");
  }
  void Run() {
    sched_param rt{};
    rt.sched_priority = 60;
    realtime_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &rt) == 0;
    int last = ReadFd(step_fd_);
    while (!stop_) {
      const int v = ReadFd(step_fd_);
      if (v && !last) {
        const int sign = ReadFd(dir_fd_) ? 1 : -1;
        ++pulses_;
        {
          std::lock_guard lock(mutex_);
          edges_.push_back(Clock::now());
        }
        if (slip_ > 0)
          --slip_;
        else
          position_ += sign;
        SetSwitch(AtHome());
      }
      last = v;
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
  }

  const SimChip& chip_;
  int step_fd_ = -1, dir_fd_ = -1;
  std::atomic<long> position_, pulses_{0}, slip_{0};
  std::atomic<bool> stop_{false}, switch_broken_{false}, realtime_{false};
  bool closed_ = true;  // forces the first SetSwitch to write
  std::mutex mutex_;
  std::vector<Clock::time_point> edges_;
  std::thread thread_;
};


}  // namespace sherd::test
