// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The turntable from the board laid face up on the platter and seen at several commanded
// angles. Each view's board pose (cv::solvePnP with the calibrated camera) turns about the
// axis: the axis direction is the common fixed direction of the relative rotations, its
// position the least-squares centre of the board's circles, and the platter's surface lies
// the board's thickness below the printed face. The measured turn against the commanded one
// tells whether the motor takes the configured steps per turn and turns the right way.

#include <string>
#include <vector>

#include "common/calib/intrinsics.h"

namespace sherd {

struct PlatterView {
  std::string name;
  BoardDetection detection;
  double commanded_rad = 0;  // the platter angle the scan program asked for
};

struct TurntableCalibrationResult {
  Rigid3d camera_from_turntable = Rigid3d::Identity();
  // Platter angle turned per commanded angle: 1 when the motor is as configured, 0.5 or 2
  // for a driver one microstepping notch off, negative when it turns the other way.
  double turn_ratio = 1;
  std::vector<double> measured_deg;  // per used view, from the first
  double circle_rms_mm = 0;          // the corners' distance from their fitted circles
  std::vector<std::string> used;
  std::vector<RefusedView> refused;
};

// `design_camera_from_turntable` fixes what the board cannot: where the turntable's x axis
// points (its projection on the platter's plane), i.e. which way angle 0 faces.
// Throws InputError when fewer than 3 views show the board or the views do not turn.
TurntableCalibrationResult CalibrateTurntable(const BoardSpec& board, const std::vector<PlatterView>& views,
                                              const PinholeCamera& camera,
                                              const Rigid3d& design_camera_from_turntable);

}  // namespace sherd
