// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/calib/rig_calibration.h"

#include <cmath>
#include <map>
#include <numbers>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/base/json_util.h"
#include "common/calib/projector.h"
#include "common/calib/radiometry.h"
#include "common/calib/turntable.h"
#include "common/io/image_io.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Captures {
  fs::path dir;
  json manifest;
  BoardSpec board;
  Calibration design;
  std::string where;  // the manifest's path, for messages
};

Captures ReadCaptures(const fs::path& dir) {
  Captures c;
  c.dir = dir;
  const fs::path file = dir / kCapturesManifest;
  c.where = file.string();
  SHERD_CHECK_INPUT(fs::exists(file), c.where, ": no calibration captures here (sherd-scan calibrate writes them)");
  const auto bytes = ReadFileBytes(file);
  c.manifest = ParseJsonText(std::string(bytes.begin(), bytes.end()), c.where);
  const std::string format = JsonGet<std::string>(c.manifest, "format", c.where);
  SHERD_CHECK_INPUT(format == kCapturesFormat, c.where, ": format is '", format, "', expected '", kCapturesFormat, "'");
  c.board = BoardSpec::FromJson(JsonGet<json>(c.manifest, "board", c.where), c.where + ": board");
  c.design = ParseCalibration(JsonGet<json>(c.manifest, "design", c.where).dump(), c.where + ": design");
  return c;
}

cv::Mat ReadGrey(const Captures& c, const std::string& rel) {
  try {
    return BoardGrey(ReadImage(c.dir / rel));
  } catch (const InputError& e) {
    throw InputError(Cat((c.dir / rel).string(), ": ", e.what()));
  }
}

json Refusals(const std::vector<RefusedView>& r) {
  json out = json::array();
  for (const auto& v : r) out.push_back({{"capture", v.name}, {"reason", v.reason}});
  return out;
}

json IntrinsicsReport(const IntrinsicsResult& r) {
  return {{"rms_px", r.rms_px}, {"views", r.used}, {"view_rms_px", r.view_rms_px},
          {"sigma", {{"fx", r.sigma[0]}, {"fy", r.sigma[1]}, {"cx", r.sigma[2]}, {"cy", r.sigma[3]},
                     {"distortion", std::vector<double>(r.sigma.begin() + 4, r.sigma.end())}}},
          {"refused", Refusals(r.refused)}, {"warnings", r.warnings}};
}

void Camera(const Captures& c, const RigCalibrationOptions& o, std::vector<BoardView>* views,
            std::map<std::string, Rigid3d>* camera_from_board, RigCalibration* out) {
  const json& held = JsonGet<json>(c.manifest, "held", c.where);
  if (held.empty()) return;  // the camera and the projector stay as the design has them
  for (const auto& h : held) {
    const std::string name = JsonGet<std::string>(h, "name", c.where + ": held");
    views->push_back({name, DetectBoard(c.board, ReadGrey(c, JsonGet<std::string>(h, "board", c.where + ": " + name)))});
  }
  const auto& cam = c.design.cameras.at(0).intrinsics;
  const IntrinsicsResult r = CalibrateIntrinsics(c.board, *views, cam.width, cam.height, o.camera);
  CameraCalibration& dst = out->calibration.cameras.at(0);
  dst.intrinsics = r.camera;
  dst.reprojection_rms_px = r.rms_px;
  for (std::size_t k = 0; k < r.used.size(); ++k) (*camera_from_board)[r.used[k]] = r.camera_from_board[k];
  out->report["camera"] = IntrinsicsReport(r);
  for (const auto& w : r.warnings) out->warnings.push_back("camera: " + w);
}

void Projector(const Captures& c, const RigCalibrationOptions& o, const std::vector<BoardView>& camera_views,
               RigCalibration* out) {
  std::vector<BoardView> views;
  std::size_t i = 0;
  for (const auto& h : JsonGet<json>(c.manifest, "held", c.where)) {
    const BoardView& cv = camera_views[i++];
    if (!h.contains("u") || !cv.detection.ok()) continue;
    const cv::Mat u = ReadImage(c.dir / JsonGet<std::string>(h, "u", c.where));
    const cv::Mat v = ReadImage(c.dir / JsonGet<std::string>(h, "v", c.where));
    SHERD_CHECK_INPUT(u.type() == CV_32F && v.type() == CV_32F, c.where, ": ", cv.name,
                      ": projector coordinates must be float TIFF images");
    views.push_back({cv.name, ProjectorCorners(c.board, cv.detection, u, v)});
  }
  if (views.empty()) return;  // the projector was not captured: its design stays
  const PinholeCamera& cam = out->calibration.cameras[0].intrinsics;
  const auto& p = c.design.projector;
  const ProjectorCalibrationResult r =
      CalibrateProjector(c.board, camera_views, views, cam, p.width, p.height, o.projector);
  out->calibration.projector = r.intrinsics.camera;
  out->calibration.cameras[0].camera_from_projector = r.camera_from_projector;
  json rep = IntrinsicsReport(r.intrinsics);
  rep["stereo_rms_px"] = r.stereo_rms_px;
  rep["stereo_views"] = r.views;
  out->report["projector"] = rep;
  for (const auto& w : r.intrinsics.warnings) out->warnings.push_back("projector: " + w);
}

// The colours' white level and falloff from the contrast at the held poses the camera was
// solved from; captures made before contrast images were kept leave the radiometry unknown.
void SolveRadiometry(const Captures& c, const std::map<std::string, Rigid3d>& camera_from_board, RigCalibration* out) {
  std::vector<RadiometryView> views;
  for (const auto& h : JsonGet<json>(c.manifest, "held", c.where)) {
    const std::string name = JsonGet<std::string>(h, "name", c.where + ": held");
    const auto pose = camera_from_board.find(name);
    if (!h.contains("contrast") || pose == camera_from_board.end()) continue;
    views.push_back({name, pose->second, ReadImage(c.dir / JsonGet<std::string>(h, "contrast", c.where))});
  }
  const json camera = c.manifest.value("camera", json::object());
  if (views.empty() || !camera.contains("exposure_us")) return;
  const CameraCalibration& cam = out->calibration.cameras[0];
  const RadiometryResult r = CalibrateRadiometry(c.board, views, cam.intrinsics, cam.camera_from_projector,
                                                 JsonGet<double>(camera, "exposure_us", c.where + ": camera"),
                                                 camera.value("gain", 1.0));
  out->calibration.cameras[0].radiometry = r.radiometry;
  out->report["radiometry"] = {{"white_level", r.radiometry.white_level}, {"falloff", r.radiometry.falloff},
                               {"reference_mm", r.radiometry.reference_mm}, {"rms_log", r.rms_log},
                               {"samples", r.samples}, {"views", r.views}, {"distance_ratio", r.distance_ratio},
                               {"board_white_albedo", c.board.white_albedo}};
  for (const auto& w : r.warnings) out->warnings.push_back(w);
}

// A motor that does not turn as configured is refused with what to change: both faults at
// once when it has both.
void CheckTurn(double ratio, long configured, double tolerance) {
  std::vector<std::string> faults;
  if (ratio < 0)
    faults.push_back("the platter turns the wrong way (clockwise seen from above): set dir_invert = true in "
                     "[turntable] (the virtual rig: [sim.turntable]), or swap one of the motor's coil pairs");
  // A microstepping setting is off by a power of two: name that count, not the measured one
  // with its noise.
  const double octaves = std::round(std::log2(std::abs(ratio)));
  const bool power_of_two = std::abs(std::abs(ratio) / std::exp2(octaves) - 1) < 0.01;
  const double measured = double(configured) / (power_of_two ? std::exp2(octaves) : std::abs(ratio));
  if (std::abs(std::abs(ratio) - 1) > tolerance)
    faults.push_back(Cat("the motor takes ", std::lround(measured),
                         " steps per turn, not the configured ", configured,
                         " (is the driver's microstepping set as the rig file's `microstepping`?)"));
  if (faults.empty()) return;
  std::string msg = Cat("turntable: the platter turned ", ratio * 100, " % of each commanded angle: ", faults[0]);
  if (faults.size() > 1) msg += "; and " + faults[1];
  throw InputError(msg);
}

void Turntable(const Captures& c, const RigCalibrationOptions& o, RigCalibration* out) {
  std::vector<PlatterView> views;
  for (const auto& p : JsonGet<json>(c.manifest, "platter", c.where)) {
    const std::string name = JsonGet<std::string>(p, "name", c.where + ": platter");
    views.push_back({name, DetectBoard(c.board, ReadGrey(c, JsonGet<std::string>(p, "board", c.where + ": " + name))),
                     JsonGet<double>(p, "commanded_deg", c.where + ": " + name) * std::numbers::pi / 180});
  }
  if (views.empty()) return;
  const TurntableCalibrationResult r = CalibrateTurntable(
      c.board, views, out->calibration.cameras[0].intrinsics, c.design.cameras.at(0).camera_from_turntable);
  const long configured = c.manifest.value("configured_steps_per_turn", c.design.steps_per_turn);
  CheckTurn(r.turn_ratio, configured, o.max_turn_error);
  out->calibration.cameras[0].camera_from_turntable = r.camera_from_turntable;
  out->calibration.steps_per_turn = configured;
  out->calibration.direction = +1;
  out->report["turntable"] = {{"turn_ratio", r.turn_ratio}, {"measured_deg", r.measured_deg},
                              {"circle_rms_mm", r.circle_rms_mm}, {"views", r.used},
                              {"refused", Refusals(r.refused)}};
}

}  // namespace

void RigCalibrationOptions::Check() const {
  camera.Check();
  projector.Check();
  SHERD_CHECK_INPUT(max_turn_error > 0 && max_turn_error < 0.5, "max_turn_error must be in (0, 0.5)");
}

RigCalibration SolveRigCalibration(const fs::path& dir, const RigCalibrationOptions& o) {
  o.Check();
  const Captures c = ReadCaptures(dir);
  RigCalibration out;
  out.calibration = c.design;
  std::vector<BoardView> camera_views;
  std::map<std::string, Rigid3d> camera_from_board;
  Camera(c, o, &camera_views, &camera_from_board, &out);
  Projector(c, o, camera_views, &out);
  SolveRadiometry(c, camera_from_board, &out);
  Turntable(c, o, &out);
  out.report["warnings"] = out.warnings;
  out.calibration.record = {{"date", c.manifest.value("date", std::string())},
                            {"rig", c.manifest.value("rig", std::string())},
                            {"board", c.board.ToJson()}};
  out.calibration.record.update(out.report);
  return out;
}

}  // namespace sherd
