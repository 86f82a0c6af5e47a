// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The rig's calibration, calibration.json ("format": "sherd-calibration/1", docs/formats.md).
// Layout (every transform 16 numbers, row-major):
//   { "format": "sherd-calibration/1", "units": "mm",
//     "cameras":  [{"name", "width", "height", "K": [9], "distortion": [...],
//                   "reprojection_rms_px", "radiometry": {...} (optional)}],
//     "projector": {"width", "height", "K": [9], "distortion": [...],
//                   "camera_from_projector": [[16] per camera]},
//     "turntable": {"camera_from_turntable": [[16] per camera], "steps_per_turn",
//                   "direction": +1 | -1},
//     "record": {...} }   (optional: date, captures, residuals, uncertainties)
// "direction" is the sign of the platter angle for positive motor steps.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/geometry/transform.h"
#include "common/sl/camera.h"

namespace sherd {

// What a pixel's white - black level means: the projector's light reflected by the surface.
// A Lambertian surface of albedo a, at distance d from the projector and turned theta from
// it, gives   white - black = white_level * a * cos(theta) * (reference_mm / d)^falloff
// 8-bit grey levels at the camera's exposure_us x gain; a capture at other settings scales
// by theirs. falloff is 2 for a projector (a pixel's light spreads over d^2); the virtual
// rig's kind projector has 0. white_level 0: not measured -- colours are then relative
// (white_level taken as 255) and only their ratios mean anything.
struct Radiometry {
  double white_level = 0;
  double reference_mm = 400;
  double falloff = 2;
  double exposure_us = 16000, gain = 1;
  bool Known() const { return white_level > 0; }
  void Check() const;
};

struct CameraCalibration {
  std::string name = "cam0";
  PinholeCamera intrinsics;
  double reprojection_rms_px = 0;
  Radiometry radiometry;
  Rigid3d camera_from_projector = Rigid3d::Identity();
  Rigid3d camera_from_turntable = Rigid3d::Identity();
};

struct Calibration {
  std::vector<CameraCalibration> cameras;
  PinholeCamera projector;
  long steps_per_turn = 3200 * 16;
  int direction = +1;
  // How it was made, when it was calibrated: date, captures, residuals and uncertainties
  // ("record" in the file; null for a design or a hand-made calibration).
  nlohmann::json record;

  void Check() const;  // throws InputError
};


Calibration ParseCalibration(const std::string& json_text, const std::string& name);
Calibration ReadCalibration(const std::filesystem::path& path);
std::string SerializeCalibration(const Calibration& calibration);
void WriteCalibration(const std::filesystem::path& path, const Calibration& calibration);

// An OpenCV FileStorage calibration (YAML or XML, as written by OpenCV's calibration
// samples: camera_matrix / distortion_coefficients, optionally image_width/height).
// Only the camera intrinsics are taken; the caller supplies the rest.
PinholeCamera ImportOpenCvIntrinsics(const std::filesystem::path& path);

}  // namespace sherd
