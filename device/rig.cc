// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/rig.h"

#include <algorithm>

#include "common/base/error.h"
#include "common/io/ply.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Residuals past these say the calibration did not hold (a moved board, a wrong board size).
constexpr double kMaxCameraRmsPx = 1.0, kMaxProjectorRmsPx = 1.0;

// A calibration of another camera or projector, or one whose residuals are out of bounds, is
// refused before anything is captured with it.
void CheckCalibrationFits(const Calibration& cal, const Rig& rig, const fs::path& file) {
  const std::string where = file.string();
  const auto& cam = cal.cameras.at(0);
  const auto modes = rig.camera->Modes();
  const bool fits = std::any_of(modes.begin(), modes.end(), [&](const CameraMode& m) {
    return m.width == cam.intrinsics.width && m.height == cam.intrinsics.height;
  });
  SHERD_CHECK_INPUT(fits, where, ": calibrated for a ", cam.intrinsics.width, "x", cam.intrinsics.height, " camera; ",
                    rig.camera->Id(), " has no such mode");
  const ProjectorInfo p = rig.projector->Info();
  SHERD_CHECK_INPUT(cal.projector.width == p.width && cal.projector.height == p.height, where, ": calibrated for a ",
                    cal.projector.width, "x", cal.projector.height, " projector, but ", rig.projector->Id(), " is ",
                    p.width, "x", p.height);
  SHERD_CHECK_INPUT(cam.reprojection_rms_px <= kMaxCameraRmsPx, where, ": the camera's reprojection RMS is ",
                    cam.reprojection_rms_px, " px (at most ", kMaxCameraRmsPx, "): calibrate again (sherd-scan calibrate)");
  const double prms = cal.record.is_object() && cal.record.contains("projector")
                          ? cal.record["projector"].value("rms_px", 0.0) : 0.0;
  SHERD_CHECK_INPUT(prms <= kMaxProjectorRmsPx, where, ": the projector's reprojection RMS is ", prms, " px (at most ",
                    kMaxProjectorRmsPx, "): calibrate again (sherd-scan calibrate)");
}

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
  if (!calibration.empty()) {
    rig->calibration = ReadCalibration(calibration);
    CheckCalibrationFits(rig->calibration, *rig, calibration);
  } else if (rig->world) {
    rig->calibration = rig->world->NominalCalibration();
  } else {
    throw InputError(Cat(c.name, ": a real rig needs a calibration; run `sherd-scan calibrate --rig RIG --out DIR`, then ",
                         "set calibration = \"DIR/calibration.json\" in the rig file or pass --calibration"));
  }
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

void CreateOutputDir(const fs::path& out, const std::string& hint) {
  SHERD_CHECK_INPUT(!out.empty(), "--out is required");
  if (fs::exists(out) && !fs::is_empty(out))
    throw InputError(Cat(out.string(), ": already exists and is not empty; ", hint));
  fs::create_directories(out);
}

void CreateSessionDir(const fs::path& out, const std::string& hint) {
  CreateOutputDir(out, hint);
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

ViewOptions ProcessingFor(ViewOptions o, const Rig& rig) {
  o.triangulate.exposure_ratio =
      ExposureRatio(rig.calibration.cameras[0].radiometry, rig.config.camera.exposure_us, rig.config.camera.gain);
  return o;
}

}  // namespace sherd
