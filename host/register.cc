// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/register.h"

#include <tbb/parallel_for.h>

#include <chrono>

#include "common/error.h"
#include "common/file_util.h"
#include "common/ply.h"
#include "common/progress.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

PoseErrors ComparePoses(const std::vector<Rigid3d>& est, const std::vector<Rigid3d>& truth) {
  SHERD_CHECK_INPUT(est.size() == truth.size() && !est.empty(), "pose comparison: ", est.size(), " vs ", truth.size(),
                    " poses");
  PoseErrors e;
  for (std::size_t k = 0; k < est.size(); ++k) {
    const Rigid3d rel_est = est[0].inverse() * est[k], rel_true = truth[0].inverse() * truth[k];
    const Rigid3d d = rel_true.inverse() * rel_est;
    const double r = RotationAngle(d) * 180 / M_PI, t = d.translation().norm();
    e.max_rotation_deg = std::max(e.max_rotation_deg, r);
    e.max_translation_mm = std::max(e.max_translation_mm, t);
    e.mean_rotation_deg += r / double(est.size());
    e.mean_translation_mm += t / double(est.size());
  }
  return e;
}

std::vector<PointCloud> ReadSessionViews(const Session& s) {
  std::vector<PointCloud> views(s.views.size());
  tbb::parallel_for(std::size_t(0), s.views.size(), [&](std::size_t k) {
    views[k] = ReadPly(s.views[k].file).cloud;
    SHERD_CHECK_INPUT(!views[k].empty(), s.views[k].file.string(), ": no points");
    if (!views[k].HasNormals()) EstimateNormals(&views[k]);  // the camera sits at the origin
  });
  return views;
}

json RegisterSession(const fs::path& dir, const fs::path& out_model, const RegisterOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const Session s = ReadSession(dir);
  SHERD_CHECK_INPUT(s.views.size() >= 2, (dir / "session.json").string(), ": ", s.views.size(),
                    " decoded views; registration needs at least two");
  if (out_model.has_parent_path()) fs::create_directories(out_model.parent_path());
  ProgressBar bar("register", o.quiet);
  bar.Update(0, 3, "reading views");
  std::vector<PointCloud> views = ReadSessionViews(s);
  std::vector<Rigid3d> prior;
  for (const auto& v : s.views) prior.push_back(CoarseCameraFromObject(s.calibration, v).inverse());
  bar.Update(1, 3, "pairwise ICP and pose graph");
  const MultiviewResult mv = RegisterViews(views, prior, o.multiview);
  bar.Update(2, 3, "fusing");
  tbb::parallel_for(std::size_t(0), views.size(), [&](std::size_t k) {
    const Rigid3d& t = mv.object_from_camera[k];
    for (auto& p : views[k].positions) p = (t * p.cast<double>()).cast<float>();
    for (auto& n : views[k].normals) n = (t.linear() * n.cast<double>()).cast<float>();
  });
  FusionReport fr;
  const PointCloud model = FuseViews(views, o.fusion, &fr);
  WritePly(out_model, model);
  bar.Finish();

  json jviews = json::array(), jedges = json::array();
  for (std::size_t k = 0; k < s.views.size(); ++k) {
    const Rigid3d change = prior[k].inverse() * mv.object_from_camera[k];
    jviews.push_back({{"index", s.views[k].index},
                      {"file", fs::relative(s.views[k].file, dir).string()},
                      {"angle_deg", s.views[k].angle_deg},
                      {"object_from_camera", TransformToJson(mv.object_from_camera[k])},
                      {"change_from_prior_deg", RotationAngle(change) * 180 / M_PI},
                      {"change_from_prior_mm", change.translation().norm()}});
  }
  for (const auto& e : mv.edges)
    jedges.push_back({{"a", s.views[std::size_t(e.i)].index},
                      {"b", s.views[std::size_t(e.j)].index},
                      {"used", e.used},
                      {"fitness", e.fitness},
                      {"rmse_mm", e.rmse_mm},
                      {"iterations", e.iterations}});
  json r = {{"format", "sherd-registration/1"},
            {"units", "mm"},
            {"session", fs::absolute(dir).lexically_normal().string()},
            {"model", out_model.filename().string()},
            {"frame", "object"},
            {"views", jviews},
            {"edges", jedges},
            {"pose_graph", {{"iterations", mv.graph.iterations}, {"initial_cost", mv.graph.initial_cost}, {"final_cost", mv.graph.final_cost}}},
            {"fusion", {{"cell_mm", o.fusion.cell_mm}, {"input_points", fr.input_points}, {"points", fr.output_points}}}};
  std::vector<Rigid3d> truth;
  for (const auto& v : s.views)
    if (v.true_camera_from_object) truth.push_back(v.true_camera_from_object->inverse());
  if (truth.size() == s.views.size()) {
    const PoseErrors pe = ComparePoses(mv.object_from_camera, truth), prior_error = ComparePoses(prior, truth);
    r["truth"] = {{"max_rotation_error_deg", pe.max_rotation_deg},
                  {"mean_rotation_error_deg", pe.mean_rotation_deg},
                  {"max_translation_error_mm", pe.max_translation_mm},
                  {"mean_translation_error_mm", pe.mean_translation_mm},
                  {"prior_max_rotation_error_deg", prior_error.max_rotation_deg},
                  {"prior_max_translation_error_mm", prior_error.max_translation_mm},
                  {"note", "poses relative to view 0 against the virtual rig's truth"}};
  }
  r["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fs::path report = out_model;
  report.replace_extension(".json");
  WriteFileAtomically(report, r.dump(2) + "\n");
  return r;
}

}  // namespace sherd
