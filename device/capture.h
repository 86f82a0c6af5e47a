// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One view captured into a scan session (DESIGN.md): the pattern sequence's raw images,
// the calibration, and on the virtual rig the ground truth of the view.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace sherd {

struct CaptureOptions {
  std::string rig = "sim";
  std::string object = "builtin:amphora";
  std::filesystem::path out;
  double angle_deg = 0;
  std::filesystem::path patterns_dir;  // PNG sequence shown in name order; empty = test patterns
  nlohmann::json rig_params;           // backend parameters (the sim world's config)
  std::function<void(int done, int total)> progress;
  void Check() const;
};

// The test sequence used until structured-light patterns exist: white, black, and four
// phase-shifted vertical sinusoids (period 32 projector pixels).
std::vector<cv::Mat> TestPatterns(int width, int height);
// Reads a folder of PNG patterns in name order; throws InputError naming the file at fault.
std::vector<cv::Mat> ReadPatternFolder(const std::filesystem::path& dir, int width, int height,
                                       std::vector<std::string>* names);

// Captures and writes the session; returns its session.json. Throws DeviceFault or
// InputError; files already written stay valid (each appears only when complete).
nlohmann::json CaptureView(const CaptureOptions& options);

}  // namespace sherd
