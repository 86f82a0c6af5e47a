// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/session.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/session_file.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int CameraIndex(const Calibration& c, const SessionFileView& v, const std::string& where) {
  if (c.cameras.size() == 1) return 0;
  if (v.camera_index) {
    const int k = *v.camera_index;
    SHERD_CHECK_INPUT(k >= 0 && k < int(c.cameras.size()), where, ".camera: no camera ", k, " in the calibration");
    return k;
  }
  if (v.camera.empty()) return 0;
  for (std::size_t k = 0; k < c.cameras.size(); ++k)
    if (c.cameras[k].name == v.camera) return int(k);
  throw InputError(Cat(where, ".camera: \"", v.camera, "\" is not a camera of the calibration"));
}

}  // namespace

Session ReadSession(const fs::path& dir) {
  Session s;
  s.dir = dir;
  const fs::path file = dir / "session.json";
  SHERD_CHECK_INPUT(fs::exists(file), dir.string(), ": not a scan session (no session.json)");
  s.file = ReadSessionFile(file);
  const std::string where = file.string();
  s.calibration = ReadCalibration(dir / "calibration.json");
  std::map<int, Rigid3d> truth;
  if (s.file.ground_truth) {
    if (!s.file.ground_truth->mesh.empty()) s.truth_mesh = dir / s.file.ground_truth->mesh;
    for (const auto& t : s.file.ground_truth->views) truth[t.index] = t.camera_from_object;
  }
  for (std::size_t k = 0; k < s.file.views.size(); ++k) {
    const SessionFileView& v = s.file.views[k];
    const std::string w = Cat(where, ": views[", k, "]");
    SHERD_CHECK_INPUT(!v.file.empty(), w, ": no cloud (status \"", v.status, "\"); decode the raw view first");
    SessionView view;
    view.index = v.index;
    view.angle_deg = v.angle_deg;
    view.file = dir / v.file;
    view.points = v.points;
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
