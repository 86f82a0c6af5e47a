// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Calibrations made by other tools, in OpenCV's FileStorage (YAML or XML). Tools name their
// matrices differently and store the projector's pose either way round, so the user states
// both: the key of each matrix, and what R and T map.

#include <filesystem>
#include <string>

#include "common/sl/calibration.h"

namespace sherd {

struct OpenCvImport {
  std::string camera_matrix = "camera_matrix";
  std::string camera_distortion = "distortion_coefficients";
  std::string projector_matrix, projector_distortion;  // empty: the file has no projector
  std::string rotation, translation;                   // empty: no camera_from_projector
  // "projector_from_camera" (cv::stereoCalibrate's R, T with the camera first) or
  // "camera_from_projector".
  std::string rt = "projector_from_camera";
  double millimetres_per_unit = 1;  // of T: 1000 for a file in metres
  // Image sizes, where the file has no image_width / image_height (or camera_width ...).
  int camera_width = 0, camera_height = 0, projector_width = 0, projector_height = 0;
  void Check() const;
};

// `base` supplies what the file does not hold (the turntable, a projector not in the file).
// Throws InputError naming the file and the key.
Calibration ImportOpenCv(const std::filesystem::path& path, const OpenCvImport& keys, Calibration base);

}  // namespace sherd
