// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A scan session as the host reads it (docs/formats.md: session.json, calibration.json,
// views/NNN.ply), and the coarse pose each view has from the rig alone.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/base/json_util.h"
#include "common/io/session_file.h"
#include "common/sl/calibration.h"

namespace sherd {

struct SessionView {
  int index = 0;
  double angle_deg = 0;     // platter angle
  int camera = 0;           // index into the calibration's cameras
  std::filesystem::path file;  // absolute
  long points = 0;
  // On the virtual rig: the true camera_from_object.
  std::optional<Rigid3d> true_camera_from_object;
};

struct Session {
  std::filesystem::path dir;
  SessionFile file;  // session.json as read
  Calibration calibration;
  std::vector<SessionView> views;  // decoded views, by index
  std::filesystem::path truth_mesh;  // empty unless the virtual rig wrote one
};

// Reads session.json and calibration.json. Throws InputError naming the file and the
// entry at fault. A session that stopped early is read as far as it got.
Session ReadSession(const std::filesystem::path& dir);

// camera_from_object = camera_from_turntable * turntable_from_object, where
// turntable_from_object = Rz(angle) (docs/frames.md).
Rigid3d CoarseCameraFromObject(const Calibration& calibration, const SessionView& view);

}  // namespace sherd
