// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One view captured into a scan session (docs/formats.md): the pattern sequence's raw images,
// the calibration, and on the virtual rig the ground truth of the view.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/io/session_file.h"
#include "common/sl/patterns.h"
#include "common/sl/view_pipeline.h"
#include "device/rig_config.h"

namespace sherd {

struct CaptureOptions {
  RigConfig rig = DefaultRigConfig();  // backends, patterns, camera settings
  std::string object;                  // virtual rig: replaces the configuration's object
  std::filesystem::path out;
  double angle_deg = 0;
  // PNG sequence shown in name order instead of Sherd's patterns: captured raw, not decoded.
  std::filesystem::path patterns_dir;
  bool save_raw = false;               // keep the raw frames (always with patterns_dir)
  ViewOptions processing;
  std::function<void(int done, int total)> progress;
  void Check() const;
};

// Reads a folder of PNG patterns in name order; throws InputError naming the file at fault.
std::vector<cv::Mat> ReadPatternFolder(const std::filesystem::path& dir, int width, int height,
                                       std::vector<std::string>* names);

// Captures and writes the session; returns its session.json. Throws DeviceFault or
// InputError; files already written stay valid (each appears only when complete).
SessionFile CaptureView(const CaptureOptions& options);

}  // namespace sherd
