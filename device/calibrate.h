// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd-scan calibrate`: the board captured in every pose calibration needs, then the rig
// solved from those captures (common/calib/rig_calibration.h) and calibration.json written.
//   held poses: the board before the camera, tilted, over the whole field; at each one a
//               lit frame (camera) and the pattern sequence with row codes (projector);
//   platter:    the board laid face up on the platter, one lit frame at each of several
//               commanded angles (the axis, and the motor's steps and direction).
// On the virtual rig the board moves by itself; on a real rig the operator shows it and each
// pose is taken once the board is still and unlike those taken. Captures go to OUT/captures/ as they are
// taken (captures.json last), so `sherd calibrate OUT` can solve them again on the host.

#include <filesystem>
#include <functional>
#include <string>

#include "common/calib/board.h"
#include "common/calib/rig_calibration.h"
#include "device/board_steady.h"
#include "device/rig_config.h"

namespace sherd {

struct CalibrateOptions {
  RigConfig rig = DefaultRigConfig();
  std::filesystem::path out;
  BoardSpec board;
  int held_poses = 15;
  int platter_views = 8;
  bool camera = true;      // capture the held poses (without them the rig's calibration keeps its
                           // camera and projector: the turntable alone, after it was moved)
  bool projector = true;   // capture the pattern sequence at the held poses
  bool turntable = true;   // capture the platter views
  // The board is white paper: the camera's exposure for calibration, against the scan's.
  double exposure_scale = 0.5;
  RigCalibrationOptions solve;
  std::function<void(const std::string& step, int done, int total)> progress;
  // On a real rig, what the operator should do now ("hold the board still", ...).
  std::function<void(const std::string& what)> tell;
  SteadyBoardOptions steady;
  // The virtual rig as a real one: its board is not moved by the rig but shown by someone
  // else (a test playing the operator), and each pose is waited for.
  bool operator_shows_board = false;
  void Check() const;
};

// Captures, solves and writes OUT/calibration.json and OUT/calibration_report.json. Throws
// InputError (exit 2) when the captures cannot calibrate the rig (a board never seen, a
// motor that does not turn as configured); then no calibration.json is written.
RigCalibration CalibrateRig(const CalibrateOptions& options);

}  // namespace sherd
