// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/io/session_file.h"

#include <cmath>
#include <initializer_list>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/base/json_util.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The object's keys other than the typed ones.
json Rest(const json& j, std::initializer_list<const char*> typed) {
  json rest = json::object();
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const char* k : typed) known = known || it.key() == k;
    if (!known) rest[it.key()] = it.value();
  }
  return rest;
}

void Merge(json* out, const json& extra) {
  for (auto it = extra.begin(); it != extra.end(); ++it) (*out)[it.key()] = it.value();
}

SessionFileView ViewFromJson(const json& v, const std::string& w) {
  SHERD_CHECK_INPUT(v.is_object(), w, ": a view must be an object");
  SessionFileView view;
  view.index = JsonGet<int>(v, "index", w);
  view.angle_deg = JsonGet<double>(v, "angle_deg", w);
  SHERD_CHECK_INPUT(std::isfinite(view.angle_deg), w, ".angle_deg is not finite");
  SHERD_CHECK_INPUT(v.contains("file"), w, ": missing key 'file'");
  view.file = JsonGetOr<std::string>(v, "file", "", w);
  view.points = JsonGetOr<long>(v, "points", 0, w);
  view.status = JsonGetOr<std::string>(v, "status", "", w);
  if (v.contains("camera")) {
    if (v["camera"].is_number_integer())
      view.camera_index = v["camera"].get<int>();
    else
      view.camera = JsonGet<std::string>(v, "camera", w);
  }
  view.extra = Rest(v, {"index", "angle_deg", "camera", "file", "points", "status"});
  return view;
}

json ViewToJson(const SessionFileView& v) {
  json j = {{"index", v.index}, {"angle_deg", v.angle_deg}, {"points", v.points}, {"status", v.status}};
  j["file"] = v.file.empty() ? json(nullptr) : json(v.file);
  if (v.camera_index)
    j["camera"] = *v.camera_index;
  else if (!v.camera.empty())
    j["camera"] = v.camera;
  Merge(&j, v.extra);
  return j;
}

}  // namespace

SessionFileTruth SessionFileTruth::FromJson(const json& g, const std::string& w) {
  SHERD_CHECK_INPUT(g.is_object(), w, ": must be an object");
  SessionFileTruth t;
  t.mesh = JsonGetOr<std::string>(g, "mesh", "", w);
  if (g.contains("views")) {
    SHERD_CHECK_INPUT(g["views"].is_array(), w, ".views must be an array");
    for (std::size_t k = 0; k < g["views"].size(); ++k) {
      const json& v = g["views"][k];
      const std::string wv = Cat(w, ".views[", k, "]");
      SessionFileTruthView tv;
      tv.index = JsonGet<int>(v, "index", wv);
      SHERD_CHECK_INPUT(v.contains("camera_from_object"), wv, ": missing key 'camera_from_object'");
      tv.camera_from_object = TransformFromJson(v["camera_from_object"], wv + ".camera_from_object");
      tv.extra = Rest(v, {"index", "camera_from_object"});
      t.views.push_back(tv);
    }
  }
  t.extra = Rest(g, {"mesh", "views"});
  return t;
}

namespace {

json TruthToJson(const SessionFileTruth& t) {
  json j = json::object();
  if (!t.mesh.empty()) j["mesh"] = t.mesh;
  json views = json::array();
  for (const auto& v : t.views) {
    json tv = {{"index", v.index}, {"camera_from_object", TransformToJson(v.camera_from_object)}};
    Merge(&tv, v.extra);
    views.push_back(tv);
  }
  j["views"] = views;
  Merge(&j, t.extra);
  return j;
}

}  // namespace

SessionFile SessionFile::FromJson(const json& j, const std::string& where) {
  SHERD_CHECK_INPUT(j.is_object() && j.value("format", json()).is_string() &&
                        j["format"].get<std::string>() == kFormat,
                    where, ": format is not \"", kFormat, "\"");
  SessionFile s;
  s.rig = j.value("rig", json::object());
  s.patterns = j.value("patterns", json());
  s.status = JsonGetOr<std::string>(j, "status", "", where);
  s.message = JsonGetOr<std::string>(j, "message", "", where);
  if (j.contains("plan")) {
    const std::string w = where + ": plan";
    const json& p = j["plan"];
    s.plan = SessionPlan{JsonGet<int>(p, "views", w), JsonGet<double>(p, "start_deg", w),
                         JsonGetOr<double>(p, "step_deg", 0, w)};
    SHERD_CHECK_INPUT(s.plan->views >= 1, w, ".views must be at least 1");
  }
  SHERD_CHECK_INPUT(j.contains("views") && j["views"].is_array(), where, ": no views[]");
  for (std::size_t k = 0; k < j["views"].size(); ++k)
    s.views.push_back(ViewFromJson(j["views"][k], Cat(where, ": views[", k, "]")));
  if (j.contains("ground_truth")) s.ground_truth = SessionFileTruth::FromJson(j["ground_truth"], where + ": ground_truth");
  s.extra = Rest(j, {"format", "rig", "plan", "patterns", "views", "status", "message", "ground_truth"});
  return s;
}

json SessionFile::ToJson() const {
  json j = {{"format", kFormat}, {"rig", rig}, {"patterns", patterns}, {"status", status}};
  if (plan) j["plan"] = {{"views", plan->views}, {"start_deg", plan->start_deg}, {"step_deg", plan->step_deg}};
  json v = json::array();
  for (const auto& view : views) v.push_back(ViewToJson(view));
  j["views"] = v;
  if (!message.empty()) j["message"] = message;
  if (ground_truth) j["ground_truth"] = TruthToJson(*ground_truth);
  Merge(&j, extra);
  return j;
}

SessionFile ReadSessionFile(const fs::path& file) { return SessionFile::FromJson(ReadJsonFile(file), file.string()); }

void WriteSessionFile(const fs::path& file, const SessionFile& session) {
  WriteFileAtomically(file, session.ToJson().dump(2) + "\n");
}

}  // namespace sherd
