// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// session.json ("format": "sherd-session/1", docs/formats.md): one type for the rig's program
// that writes it and the host that reads it. The fields both sides use are typed; the rest of
// each object (the rig block, the processing record, a view's decode figures, the virtual
// rig's truth) is kept verbatim, so a file read and written again is the same file.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/geometry/transform.h"

namespace sherd {

struct SessionFileView {
  int index = 0;
  double angle_deg = 0;  // platter angle
  // The camera that took it: by the id the rig gave it, or by index into the calibration.
  std::string camera;
  std::optional<int> camera_index;
  std::string file;  // the cloud, relative to the session; empty for a view kept raw
  long points = 0;
  std::string status;  // "decoded", or "raw" for a sequence kept but not decoded
  nlohmann::json extra = nlohmann::json::object();  // e.g. "raw", "decode"
};

struct SessionFileTruthView {
  int index = 0;
  Rigid3d camera_from_object = Rigid3d::Identity();
  nlohmann::json extra = nlohmann::json::object();
};

// The virtual rig's ground truth, for scoring only.
struct SessionFileTruth {
  std::string mesh;  // the object's mesh, relative to the session; may be empty
  std::vector<SessionFileTruthView> views;
  nlohmann::json extra = nlohmann::json::object();  // object, camera_from_turntable, ...

  // InputError naming `where` and the key at fault.
  static SessionFileTruth FromJson(const nlohmann::json& j, const std::string& where);
};

struct SessionPlan {
  int views = 0;
  double start_deg = 0;
  double step_deg = 0;
};

struct SessionFile {
  static constexpr const char* kFormat = "sherd-session/1";
  nlohmann::json rig = nlohmann::json::object();  // the rig's block (backends, ids, its config)
  std::optional<SessionPlan> plan;                // a turntable scan's; a capture has none
  nlohmann::json patterns;                        // the sequence's manifest
  std::vector<SessionFileView> views;
  std::string status;   // "scanning", "complete" or "stopped"
  std::string message;  // why it stopped, and how to resume
  std::optional<SessionFileTruth> ground_truth;
  nlohmann::json extra = nlohmann::json::object();  // "processing", ...

  nlohmann::json ToJson() const;
  // InputError naming `where` and the key at fault.
  static SessionFile FromJson(const nlohmann::json& j, const std::string& where);
};

SessionFile ReadSessionFile(const std::filesystem::path& file);
// Atomically: the file appears under its name only when whole.
void WriteSessionFile(const std::filesystem::path& file, const SessionFile& session);

}  // namespace sherd
