// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The rig as the web page drives it: a live preview with its aids, the platter, one scan at
// a time in its own thread (a request, or a browser gone away, never touches it but to ask
// how it goes or to stop it), and the sessions on the device.

#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "device/rig.h"
#include "device/rig_config.h"
#include "device/scan.h"
#include "device/serve/preview.h"

namespace sherd::serve {

struct PreviewFrame {
  std::string jpeg;
  PreviewStats stats;
  bool live = true;  // false: a scan holds the devices; this is the last frame before it
};

struct ScanRequest {
  std::string name;     // the session's folder under the sessions directory
  int views = 0;        // 0: the rig's plan
  std::string object;   // virtual rig: builtin:NAME or a mesh file; empty: the rig's
};

// A calibration of the rig from the page (`sherd-scan calibrate`'s workflow, its defaults).
struct CalibrationRequest {
  std::string name;       // its folder under the sessions directory
  int held_poses = 15;
  int platter_views = 8;
  bool camera = true, projector = true, turntable = true;
};

class RigService {
 public:
  RigService(RigConfig rig, std::filesystem::path sessions);
  ~RigService();  // stops a running scan after its current view

  nlohmann::json Status() const;
  // pattern "white" or "fringe". Frames are captured at most every `min_interval`; callers
  // in between share the last one, so many viewers cost the rig one.
  PreviewFrame Preview(const std::string& pattern, std::optional<double> exposure_us);
  nlohmann::json Jog(double degrees);  // the platter's status after the move
  void StartScan(const ScanRequest& request);  // Refused(409) while one runs or if the session exists
  void ResumeScan(const std::string& name);
  void StopScan();  // after the current view, as Ctrl-C does
  // The same slot as a scan: one job at a time. On a real rig the status's "instruction" says
  // what the operator should do (show the board, hold it still).
  void StartCalibration(const CalibrationRequest& request);
  nlohmann::json Sessions() const;
  nlohmann::json Files(const std::string& name) const;
  const std::filesystem::path& sessions() const { return sessions_; }

  std::chrono::milliseconds min_interval{400};

 private:
  Rig& PreviewRig();  // opened on demand, closed when a scan needs the devices
  void RefuseWhileScanning(const char* what) const;
  void Launch(const std::string& name, const char* kind, std::function<void()> run);
  std::function<void(const ScanProgress&)> ScanProgressSink();  // a scan's progress into the status

  const RigConfig rig_;
  const std::filesystem::path sessions_;
  mutable std::mutex mu_;  // the state below
  std::unique_ptr<Rig> preview_rig_;
  double preview_exposure_us_ = 0;
  std::chrono::steady_clock::time_point preview_at_{};
  PreviewFrame white_, fringe_;
  std::thread scan_thread_;
  std::atomic<bool> stop_{false};
  bool scanning_ = false;
  nlohmann::json scan_ = nlohmann::json::object();  // the last scan's name, state, progress
};

}  // namespace sherd::serve
