// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The whole rig from a folder of calibration captures (docs/formats.md, "Calibration
// captures"): the camera's intrinsics from the board views, the projector's intrinsics and
// camera_from_projector from the decoded pattern coordinates around each board corner
// (Moreno & Taubin 2012), the turntable's axis, camera_from_turntable, steps per turn and
// direction from the board turning on the platter. Shared by `sherd-scan calibrate` and
// `sherd calibrate`, so a calibration redone on the host is the one the rig made.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/calib/board.h"
#include "common/calib/intrinsics.h"
#include "common/sl/calibration.h"

namespace sherd {

struct RigCalibrationOptions {
  // A lens of a rig's field (30 to 40 degrees) is modelled to a hundredth of a pixel by k1, k2
  // and the tangential terms; k3 then only trades against the focal length.
  IntrinsicsOptions camera{.distortion = "k1k2p1p2"};
  IntrinsicsOptions projector{.distortion = "k1k2p1p2", .min_views = 5};
  // How far the measured turn may be from the configured one before the motor is called
  // wrong (a microstepping notch is a factor of 2, a slipping belt a few per cent).
  double max_turn_error = 0.02;
  void Check() const;
};

struct RigCalibration {
  Calibration calibration;
  nlohmann::json report;  // residuals, uncertainties, refused captures, warnings
  std::vector<std::string> warnings;
};

// The captures folder's manifest file, and the format it holds.
inline constexpr const char* kCapturesManifest = "captures.json";
inline constexpr const char* kCapturesFormat = "sherd-calibration-captures/1";

// Throws InputError naming the capture or the step at fault.
RigCalibration SolveRigCalibration(const std::filesystem::path& captures, const RigCalibrationOptions& options = {});

}  // namespace sherd
