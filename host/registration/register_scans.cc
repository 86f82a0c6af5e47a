// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/register_scans.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>

#include <chrono>
#include <cmath>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/base/json_util.h"
#include "common/base/progress.h"
#include "common/io/obj.h"
#include "common/io/ply.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

ScanUnits DecideUnits(const std::string& asked, const ScanScale& raw) {
  if (asked == "mm") return {"mm", 1, false, "stated"};
  if (asked == "cm") return {"cm", 10, false, "stated"};
  if (asked == "m") return {"m", 1000, false, "stated"};
  SHERD_CHECK_INPUT(asked == "auto", "units: '", asked, "' is not one of mm, cm, m, auto");
  const bool metres = raw.extent_mm < 8;
  return {metres ? "m" : "mm", metres ? 1000.0 : 1.0, true,
          Cat("auto: the scans are ", raw.extent_mm, " units across with points ", raw.spacing_mm, " apart; ",
              metres ? "in millimetres that would be an object too small to scan whole, so metres"
                     : "that is a size scanned in millimetres")};
}

void ScanFileOptions::Check() const {
  SHERD_CHECK_INPUT(units == "auto" || units == "mm" || units == "cm" || units == "m", "units: '", units,
                    "' is not one of mm, cm, m, auto");
  multiway.Check();
}

int ScanRegistrationReport::placed() const {
  int n = 0;
  for (bool p : multiway.placed) n += p;
  return n;
}

std::vector<std::optional<Rigid3d>> ReadPosesFile(const fs::path& file, const std::vector<fs::path>& inputs) {
  const json j = ReadJsonFile(file);
  std::vector<std::optional<Rigid3d>> poses(inputs.size());
  if (j.is_array()) {
    SHERD_CHECK_INPUT(j.size() == inputs.size(), file.string(), ": ", j.size(), " poses for ", inputs.size(), " inputs");
    for (std::size_t k = 0; k < j.size(); ++k)
      if (!j[k].is_null()) poses[k] = TransformFromJson(j[k], Cat(file.string(), ": pose ", k));
    return poses;
  }
  SHERD_CHECK_INPUT(j.is_object() && j.contains("scans") && j["scans"].is_array(), file.string(),
                    ": neither an array of transforms nor a report with \"scans\"");
  for (const auto& s : j["scans"]) {
    const std::string where = Cat(file.string(), ": scans[]");
    const fs::path name = fs::path(JsonGet<std::string>(s, "file", where)).filename();
    if (s.contains("placed") && !s["placed"].get<bool>()) continue;
    for (std::size_t k = 0; k < inputs.size(); ++k)
      if (inputs[k].filename() == name) poses[k] = TransformFromJson(s.at("model_from_scan"), Cat(where, " ", name.string()));
  }
  return poses;
}

namespace {

PointCloud ReadScan(const fs::path& file) {
  PointCloud c = ReadPointCloud(file, /*drop_nonfinite=*/true);
  SHERD_CHECK_INPUT(c.size() >= 20, file.string(), ": ", c.size(), " points; a scan to register needs at least 20");
  return c;
}

// Normals for a scan that has none, facing out of the object whatever the file's frame: one
// view is near a height field over its view direction, the points' axis of least spread; of
// its two senses, the one the surface bulges toward (the middle stands out, the rim lies
// back, as a solid seen from outside shows).
void EstimateOutwardNormals(PointCloud* c) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : c->positions) mean += p.cast<double>();
  mean /= double(c->size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : c->positions) cov += (p.cast<double>() - mean) * (p.cast<double>() - mean).transpose();
  Eigen::Vector3d d = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
  // The covariance of height and squared distance from the middle; heights about the
  // centroid sum to zero, so the distances need no mean of their own.
  double bulge = 0;
  for (const auto& p : c->positions) {
    const Eigen::Vector3d q = p.cast<double>() - mean;
    const double h = q.dot(d);
    bulge += h * (q.squaredNorm() - h * h);
  }
  if (bulge > 0) d = -d;
  const BoundingBox b = c->Bounds();
  EstimateNormals(c, 16, (mean + 10 * double((b.max - b.min).norm()) * d).cast<float>());
}

void Scale(PointCloud* c, double s) {
  if (s != 1)
    for (auto& p : c->positions) p *= float(s);
}

// Each input as one cloud in mm with normals: a file read and scaled, or a session's views
// registered and fused in its object frame.
struct Inputs {
  std::vector<PointCloud> clouds;
  std::vector<int> session_of;  // per input: index into sessions, or -1
};

Inputs ReadInputs(const std::vector<fs::path>& paths, const RegisterOptions& o, const ScanFileOptions& f,
                  ScanRegistrationReport* r) {
  Inputs in;
  in.clouds.resize(paths.size());
  in.session_of.assign(paths.size(), -1);
  std::vector<PointCloud> plain;
  std::vector<std::size_t> plain_at;
  for (std::size_t k = 0; k < paths.size(); ++k) {
    ScanInput si;
    si.path = paths[k];
    si.session = fs::is_directory(paths[k]);
    si.units = {"mm", 1, false, "a session is in mm"};
    if (si.session) {
      in.session_of[k] = int(r->sessions.size());
      r->sessions.push_back(RegisterOneSession(paths[k], o));
      in.clouds[k] = FuseViews(r->sessions.back().views, {.cell_mm = 1.0});
    } else {
      plain.push_back(ReadScan(paths[k]));
      plain_at.push_back(k);
    }
    r->inputs.push_back(si);
  }
  tbb::parallel_for(std::size_t(0), plain.size(), [&](std::size_t k) {
    PointCloud& c = plain[k];
    ScanInput& si = r->inputs[plain_at[k]];
    si.units = DecideUnits(f.units, MeasureScale(c));
    Scale(&c, si.units.to_mm);
    si.points = long(c.size());
    si.normals_estimated = !c.HasNormals();
    if (si.normals_estimated) EstimateOutwardNormals(&c);
    in.clouds[plain_at[k]] = std::move(c);
  });
  for (std::size_t k = 0; k < paths.size(); ++k)
    if (r->inputs[k].session) r->inputs[k].points = long(in.clouds[k].size());
  return in;
}

// The placed inputs in the model frame, fused: a session's views (finer than its fused
// cloud) moved by the session's pose, a scan by its own.
PointCloud FusePlaced(Inputs* in, ScanRegistrationReport* r, const RegisterOptions& o) {
  std::vector<PointCloud> all;
  for (std::size_t k = 0; k < in->clouds.size(); ++k) {
    if (!r->multiway.placed[k]) continue;
    const Rigid3d& pose = r->multiway.model_from_scan[k];
    if (in->session_of[k] < 0) {
      TransformCloud(&in->clouds[k], pose);
      all.push_back(std::move(in->clouds[k]));
      continue;
    }
    for (PointCloud& v : r->sessions[std::size_t(in->session_of[k])].views) {
      TransformCloud(&v, pose);
      all.push_back(std::move(v));
    }
  }
  for (auto& s : r->sessions) s.views.clear();
  r->fusion_cell_mm = o.fusion.cell_mm > 0 ? o.fusion.cell_mm : 2 * r->multiway.scale.spacing_mm;
  ExposureOptions exposure = o.exposure;
  exposure.max_distance_mm = r->fusion_cell_mm;
  r->exposure = NormaliseExposure(&all, exposure);
  return FuseViews(all, {.cell_mm = r->fusion_cell_mm}, &r->fusion);
}

json EdgesJson(const MultiwayResult& m) {
  json edges = json::array();
  for (const auto& e : m.edges) {
    json j = {{"a", e.i}, {"b", e.j}, {"used", e.used}, {"overlap", e.overlap}, {"rmse_mm", e.rmse_mm},
              {"a_from_b", TransformToJson(e.i_from_j)}};
    if (e.global_inliers > 0) j["global_inliers"] = e.global_inliers;
    if (!e.dropped.empty()) j["dropped"] = e.dropped;
    edges.push_back(j);
  }
  return edges;
}

json MultiwayJson(const MultiwayResult& m) {
  return {{"method", "pairwise FPFH + RANSAC (distinct motions) and point-to-plane ICP; placement by agreeing pairs, pose graph"},
          {"spacing_mm", m.scale.spacing_mm},
          {"extent_mm", m.scale.extent_mm},
          {"voxel_mm", m.global.voxel_mm},
          {"feature_radius_mm", m.global.feature_radius_mm},
          {"inlier_mm", m.global.inlier_mm},
          {"sample_mm", m.sample_mm},
          {"kernel_scale_mm", m.kernel_scale_mm},
          {"pairs_tried", m.pairs_tried},
          {"pose_graph",
           {{"iterations", m.graph.iterations}, {"initial_cost", m.graph.initial_cost}, {"final_cost", m.graph.final_cost}}},
          {"seconds", m.seconds}};
}

}  // namespace

json ScanRegistrationReport::ToJson() const {
  json r = {{"format", "sherd-registration/1"}, {"units", "mm"}, {"model", model.filename().string()}};
  r["frame"] = multiway.reference >= 0 ? Cat("scan ", multiway.reference, "'s, in mm") : "none";
  r["scans"] = json::array();
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    json s = {{"index", k},
              {"file", inputs[k].path.string()},
              {"kind", inputs[k].session ? "session" : "scan"},
              {"points", inputs[k].points},
              {"unit", inputs[k].units.name},
              {"to_mm", inputs[k].units.to_mm},
              {"unit_from", inputs[k].units.why},
              {"placed", bool(multiway.placed[k])}};
    if (!inputs[k].session) s["normals"] = inputs[k].normals_estimated ? "estimated" : "from the file";
    if (multiway.placed[k]) s["model_from_scan"] = TransformToJson(multiway.model_from_scan[k]);
    else s["why_not_placed"] = multiway.why_not[k];
    r["scans"].push_back(s);
  }
  r["edges"] = EdgesJson(multiway);
  r["multiway"] = MultiwayJson(multiway);
  r["sessions"] = json::array();
  for (const auto& s : sessions) r["sessions"].push_back(SessionReport(s));
  r["exposure"] = ExposureJson(exposure);
  r["fusion"] = {{"cell_mm", fusion_cell_mm}, {"input_points", fusion.input_points}, {"points", fusion.output_points}};
  if (mesh) r["mesh"] = MeshJson(*mesh);
  r["seconds"] = seconds;
  return r;
}

ScanRegistrationReport RegisterScanFiles(const std::vector<fs::path>& paths, const fs::path& out_model,
                                         const RegisterOptions& o, const ScanFileOptions& f) {
  f.Check();
  SHERD_CHECK_INPUT(paths.size() >= 2, "register: ", paths.size(), " scan; registering needs at least two");
  const auto t0 = std::chrono::steady_clock::now();
  if (!o.mesh.empty()) CheckMeshFile(o.mesh);
  ScanRegistrationReport r;
  r.model = out_model;
  ProgressBar bar("register", o.quiet);
  bar.Update(0, 4, "reading the scans");
  Inputs in = ReadInputs(paths, o, f, &r);
  MultiwayOptions m = f.multiway;
  if (!f.poses.empty()) m.prior = ReadPosesFile(f.poses, paths);
  bar.Update(1, 4, Cat("registering ", paths.size(), " scans pairwise (FPFH + RANSAC, ICP), pose graph"));
  r.multiway = RegisterMultiway(in.clouds, m);
  bar.Update(2, 4, "fusing");
  if (out_model.has_parent_path()) fs::create_directories(out_model.parent_path());
  const PointCloud model = FusePlaced(&in, &r, o);
  WritePly(out_model, model);
  if (!o.mesh.empty()) {
    bar.Update(3, 4, "Poisson surface");
    if (o.mesh.has_parent_path()) fs::create_directories(o.mesh.parent_path());
    r.mesh = MeshModel(model, o);
  }
  bar.Finish();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  WriteReportBeside(out_model, r.ToJson());
  return r;
}

}  // namespace sherd
