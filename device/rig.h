// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The devices of one rig made from its configuration, and the parts of a session every
// device command writes the same way (the directory, the calibration, the virtual rig's
// ground truth).

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "common/sl/calibration.h"
#include "common/sl/view_pipeline.h"
#include "device/rig_config.h"
#include "drivers/devices.h"
#include "drivers/sim/sim_rig.h"

namespace sherd {

struct Rig {
  RigConfig config;
  nlohmann::json params;  // what the backends were made from
  BackendContext context;
  std::unique_ptr<Camera> camera;
  std::unique_ptr<Projector> projector;
  std::unique_ptr<Turntable> turntable;
  std::shared_ptr<sim::World> world;  // the virtual rig's world; null on real hardware
  Calibration calibration;            // the configured file, or the virtual rig's truth
  int bits = 8;                       // camera bit depth
};

// Makes the devices. `object` (when not empty) puts that object on the virtual rig's platter.
std::unique_ptr<Rig> OpenRig(const RigConfig& config, const std::string& object = "");
// The same from a session's record of its rig (resume).
std::unique_ptr<Rig> OpenRecordedRig(const nlohmann::json& session_rig, const std::filesystem::path& session);

// Refuses a non-empty `out` (naming `hint` as the way out) and creates it.
void CreateOutputDir(const std::filesystem::path& out, const std::string& hint);
// The same, and out/views.
void CreateSessionDir(const std::filesystem::path& out, const std::string& hint);
// Writes calibration.json (and, on the virtual rig, truth/object.ply); returns the
// session's "rig" block and fills the start of "ground_truth" (null on real hardware).
nlohmann::json WriteRigFiles(const Rig& rig, const std::filesystem::path& out, nlohmann::json* ground_truth);

// The processing options for this rig's captures: the colours' exposure is the camera's
// against the one the calibration's white level was measured at.
ViewOptions ProcessingFor(ViewOptions options, const Rig& rig);

}  // namespace sherd
