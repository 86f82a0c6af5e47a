// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/session.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/error.h"
#include "common/file_util.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

json ReadJsonFile(const fs::path& file) {
  const auto bytes = ReadFileBytes(file);
  try {
    return json::parse(bytes.begin(), bytes.end());
  } catch (const json::parse_error& e) {
    throw InputError(Cat(file.string(), ": not valid JSON: ", e.what()));
  }
}

namespace {

int CameraIndex(const Calibration& c, const json& v, const std::string& where) {
  if (!v.contains("camera") || c.cameras.size() == 1) return 0;
  if (v["camera"].is_number_integer()) {
    const int k = v["camera"].get<int>();
    SHERD_CHECK_INPUT(k >= 0 && k < int(c.cameras.size()), where, ".camera: no camera ", k, " in the calibration");
    return k;
  }
  const std::string name = v["camera"].is_string() ? v["camera"].get<std::string>() : "";
  for (std::size_t k = 0; k < c.cameras.size(); ++k)
    if (c.cameras[k].name == name) return int(k);
  throw InputError(Cat(where, ".camera: \"", name, "\" is not a camera of the calibration"));
}

}  // namespace

Session ReadSession(const fs::path& dir) {
  Session s;
  s.dir = dir;
  const fs::path file = dir / "session.json";
  SHERD_CHECK_INPUT(fs::exists(file), dir.string(), ": not a scan session (no session.json)");
  s.meta = ReadJsonFile(file);
  const std::string where = file.string();
  SHERD_CHECK_INPUT(s.meta.is_object() && s.meta.value("format", "") == "sherd-session/1", where,
                    ": format is not \"sherd-session/1\"");
  s.calibration = ReadCalibration(dir / "calibration.json");
  SHERD_CHECK_INPUT(s.meta.contains("views") && s.meta["views"].is_array(), where, ": no views[]");
  std::map<int, Rigid3d> truth;
  if (s.meta.contains("ground_truth")) {
    const json& g = s.meta["ground_truth"];
    if (g.contains("mesh")) s.truth_mesh = dir / g["mesh"].get<std::string>();
    if (g.contains("views"))
      for (const auto& t : g["views"])
        truth[t.at("index").get<int>()] =
            TransformFromJson(t.at("camera_from_object"), Cat(where, ": ground_truth view ", t.at("index")));
  }
  for (std::size_t k = 0; k < s.meta["views"].size(); ++k) {
    const json& v = s.meta["views"][k];
    const std::string w = Cat(where, ": views[", k, "]");
    SHERD_CHECK_INPUT(v.is_object() && v.contains("index") && v.contains("angle_deg") && v.contains("file"), w,
                      ": needs index, angle_deg and file");
    SessionView view;
    try {
      view.index = v["index"].get<int>();
      view.angle_deg = v["angle_deg"].get<double>();
      view.file = dir / v["file"].get<std::string>();
      view.points = v.value("points", 0L);
    } catch (const json::exception& e) {
      throw InputError(Cat(w, ": ", e.what()));
    }
    SHERD_CHECK_INPUT(std::isfinite(view.angle_deg), w, ".angle_deg is not finite");
    view.camera = CameraIndex(s.calibration, v, w);
    if (truth.count(view.index)) view.true_camera_from_object = truth[view.index];
    s.views.push_back(view);
  }
  std::sort(s.views.begin(), s.views.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  return s;
}

Rigid3d CoarseCameraFromObject(const Calibration& c, const SessionView& v) {
  return c.cameras.at(std::size_t(v.camera)).camera_from_turntable * RotZ(v.angle_deg * M_PI / 180);
}

}  // namespace sherd
