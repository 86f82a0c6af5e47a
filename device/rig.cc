// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/rig.h"

#include "common/base/error.h"
#include "common/io/ply.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::unique_ptr<Rig> Open(RigConfig config, json params, const fs::path& calibration) {
  auto rig = std::make_unique<Rig>();
  rig->config = std::move(config);
  rig->params = std::move(params);
  const RigConfig& c = rig->config;
  rig->camera = MakeCamera(c.camera_backend, rig->params, rig->context);
  rig->projector = MakeProjector(c.projector_backend, rig->params, rig->context);
  rig->turntable = MakeTurntable(c.turntable_backend, rig->params, rig->context);
  if (c.IsVirtual()) {
    rig->world = sim::WorldOf(rig->context, rig->params);
    rig->bits = rig->world->rig().sensor.bits;
  }
  if (!calibration.empty())
    rig->calibration = ReadCalibration(calibration);
  else if (rig->world)
    rig->calibration = rig->world->NominalCalibration();
  else
    throw InputError("a real rig needs a calibration file (calibration = \"...\" in the rig configuration)");
  return rig;
}

}  // namespace

std::unique_ptr<Rig> OpenRig(const RigConfig& config, const std::string& object) {
  config.Check();
  json params = config.BackendParams();
  if (config.IsVirtual() && !object.empty()) params["object"] = object;
  if (config.IsVirtual() && !params.contains("object")) params["object"] = "builtin:amphora";
  return Open(config, params, config.calibration);
}

std::unique_ptr<Rig> OpenRecordedRig(const json& r, const fs::path& session) {
  const fs::path where = session / "session.json";
  SHERD_CHECK_INPUT(r.is_object() && r.contains("params"), where.string(), ": no record of the rig");
  RigConfig config = DefaultRigConfig();
  if (r.contains("config")) {
    try {
      config = RigConfigFromJson(r["config"]);
    } catch (const InputError& e) {
      throw InputError(Cat(where.string(), ": rig.config: ", e.what()));
    }
  }
  // The session's own copy of the calibration: the scan goes on as it started.
  return Open(config, r["params"], session / "calibration.json");
}

void CreateSessionDir(const fs::path& out, const std::string& hint) {
  SHERD_CHECK_INPUT(!out.empty(), "--out is required");
  if (fs::exists(out) && !fs::is_empty(out))
    throw InputError(Cat(out.string(), ": already exists and is not empty; ", hint));
  fs::create_directories(out / "views");
}

json WriteRigFiles(const Rig& rig, const fs::path& out, json* ground_truth) {
  WriteCalibration(out / "calibration.json", rig.calibration);
  *ground_truth = nullptr;
  if (rig.world) {
    const auto& w = *rig.world;
    *ground_truth = {{"object", w.scene().spec},
                     {"camera_from_turntable", TransformToJson(w.rig().camera_from_turntable)},
                     {"camera_from_projector", TransformToJson(w.rig().camera_from_projector)},
                     {"calibration", json::parse(SerializeCalibration(w.TrueCalibration()))},
                     {"views", json::array()}};
    if (w.config().as_built_seed) (*ground_truth)["as_built_seed"] = *w.config().as_built_seed;
    if (w.scene().mesh) {
      fs::create_directories(out / "truth");
      WritePly(out / "truth" / "object.ply", *w.scene().mesh);
      (*ground_truth)["mesh"] = "truth/object.ply";
    }
  }
  return {{"backend", rig.config.camera_backend},
          {"name", rig.config.name},
          {"camera", rig.camera->Id()},
          {"projector", rig.projector->Id()},
          {"turntable", rig.turntable->Id()},
          {"params", rig.params},
          {"config", rig.config.source}};
}

}  // namespace sherd
