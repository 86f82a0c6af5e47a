// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/register.h"

#include <tbb/parallel_for.h>

#include <cctype>
#include <chrono>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/base/progress.h"
#include "common/filters/edge_points.h"
#include "common/geometry/cell_grid.h"
#include "common/io/ply.h"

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

RegisteredSession RegisterOneSession(const fs::path& dir, const RegisterOptions& o) {
  RegisteredSession r;
  r.session = ReadSession(dir);
  const Session& s = r.session;
  SHERD_CHECK_INPUT(s.views.size() >= 2, (dir / "session.json").string(), ": ", s.views.size(),
                    " decoded views; registration needs at least two");
  r.views = ReadSessionViews(s);
  for (const auto& v : s.views) r.prior.push_back(CoarseCameraFromObject(s.calibration, v).inverse());
  r.multiview = RegisterViews(r.views, r.prior, o.multiview);
  tbb::parallel_for(std::size_t(0), r.views.size(),
                    [&](std::size_t k) { TransformCloud(&r.views[k], r.multiview.object_from_camera[k]); });
  return r;
}

json SessionReport(const RegisteredSession& r) {
  const Session& s = r.session;
  json jviews = json::array(), jedges = json::array();
  for (std::size_t k = 0; k < s.views.size(); ++k) {
    const Rigid3d change = r.prior[k].inverse() * r.multiview.object_from_camera[k];
    jviews.push_back({{"index", s.views[k].index},
                      {"file", fs::relative(s.views[k].file, s.dir).string()},
                      {"angle_deg", s.views[k].angle_deg},
                      {"object_from_camera", TransformToJson(r.multiview.object_from_camera[k])},
                      {"change_from_prior_deg", RotationAngle(change) * 180 / M_PI},
                      {"change_from_prior_mm", change.translation().norm()}});
  }
  for (const auto& e : r.multiview.edges)
    jedges.push_back({{"a", s.views[std::size_t(e.i)].index},
                      {"b", s.views[std::size_t(e.j)].index},
                      {"used", e.used},
                      {"fitness", e.fitness},
                      {"rmse_mm", e.rmse_mm},
                      {"iterations", e.iterations}});
  json j = {{"dir", fs::absolute(s.dir).lexically_normal().string()},
            {"views", jviews},
            {"edges", jedges},
            {"pose_graph",
             {{"iterations", r.multiview.graph.iterations},
              {"initial_cost", r.multiview.graph.initial_cost},
              {"final_cost", r.multiview.graph.final_cost}}}};
  std::vector<Rigid3d> truth;
  for (const auto& v : s.views)
    if (v.true_camera_from_object) truth.push_back(v.true_camera_from_object->inverse());
  if (truth.size() == s.views.size()) {
    const PoseErrors pe = ComparePoses(r.multiview.object_from_camera, truth), prior_error = ComparePoses(r.prior, truth);
    j["truth"] = {{"max_rotation_error_deg", pe.max_rotation_deg},
                  {"mean_rotation_error_deg", pe.mean_rotation_deg},
                  {"max_translation_error_mm", pe.max_translation_mm},
                  {"mean_translation_error_mm", pe.mean_translation_mm},
                  {"prior_max_rotation_error_deg", prior_error.max_rotation_deg},
                  {"prior_max_translation_error_mm", prior_error.max_translation_mm},
                  {"note", "poses relative to view 0 against the virtual rig's truth"}};
  }
  return j;
}

JoinResult JoinModels(const PointCloud& source, const PointCloud& target, const RegisterOptions& o) {
  o.global.Check();  // bad options are the caller's, not a failed attempt
  SHERD_CHECK_INPUT(o.join_attempts >= 1, "joining: attempts must be >= 1");
  SHERD_CHECK_INPUT(source.HasNormals() && target.HasNormals(), "joining: both models need normals");
  // ICP from each global estimate: the models' own rims (where each session's coverage
  // ends) are kept out of the pairing, as for the views.
  const PointCloud sample = SampleOnePerCell(source, o.multiview.sample_mm);
  const KnnIndex index(target.positions);
  const BoundaryTest rim(target, index);
  const std::vector<double> schedule = {2 * o.global.inlier_mm, o.global.inlier_mm, 1.0};
  auto refine = [&](JoinResult* j) {
    Rigid3d t = j->global.target_from_source;
    for (std::size_t s = 0; s <= schedule.size(); ++s) {
      IcpOptions stage = o.multiview.icp;
      if (s < schedule.size()) {
        stage.max_correspondence_mm = schedule[s];
        stage.kernel_scale_mm = schedule[s] / 3;
      } else {
        stage.max_correspondence_mm = std::max(3 * o.multiview.icp.kernel_scale_mm, 0.5);
      }
      j->icp = AlignPointToPlane(sample, target, index, t, stage, &rim);
      if (!j->icp.ok()) return false;
      t = j->icp.target_from_source;
    }
    j->target_from_source = t;
    return true;
  };
  // RANSAC can settle on a wrong consensus (a vessel is nearly symmetric): a few runs with
  // their own seeds, and the one whose ICP pairs the most of the source wins.
  JoinResult best;
  bool found = false;
  std::string last_error;
  for (int attempt = 0; attempt < o.join_attempts; ++attempt) {
    JoinResult j;
    GlobalOptions g = o.global;
    g.seed = o.global.seed + unsigned(attempt);
    j.global = AlignGlobal(source, target, g);
    if (!j.global.found) {  // too few matches: this attempt failed
      last_error = j.global.failure;
      continue;
    }
    if (!refine(&j)) {  // too few pairs
      last_error = j.icp.failure;
      continue;
    }
    j.attempts = attempt + 1;
    if (!found || j.icp.fitness > best.icp.fitness) best = j, found = true;
    if (best.icp.fitness >= o.join_accept_fitness) break;
  }
  if (!found) throw Error(Cat("joining the sessions: no alignment found (", last_error, ")"));
  if (best.icp.fitness < o.join_min_fitness)
    throw Error(Cat("joining the sessions: the best alignment pairs only ", std::lround(100 * best.icp.fitness),
                    " % of the second model's points with the first (at least ", std::lround(100 * o.join_min_fitness),
                    " % needed); are they scans of the same object?"));
  return best;
}

namespace {

json JoinReport(const JoinResult& join) {
  return {{"a_from_b", TransformToJson(join.target_from_source)},
          {"method", "FPFH + RANSAC, then point-to-plane ICP"},
          {"global",
           {{"a_points", join.global.target_points},
            {"b_points", join.global.source_points},
            {"matches", join.global.matches},
            {"inliers", join.global.inliers},
            {"iterations", join.global.iterations},
            {"fitness", join.global.fitness},
            {"attempts", join.attempts}}},
          {"icp", {{"fitness", join.icp.fitness}, {"rmse_mm", join.icp.rmse_mm}, {"iterations", join.icp.iterations}}},
          {"note", "the model is in session A's object frame"}};
}

}  // namespace

json MeshJson(const MeshReport& r) {
  json m = {{"file", r.file.filename().string()}, {"method", PoissonMethodName(r.options.method)}};
  if (r.options.method == PoissonMethod::kScreened) {
    m["description"] = "screened Poisson surface reconstruction, marching tetrahedra";
    m["voxel_mm"] = r.options.screened.voxel_mm;
    m["screening"] = r.options.screened.screening;
    json grids = json::array();
    for (const auto& g : r.solver.grids)
      grids.push_back({{"step_mm", g.step_mm},
                       {"nodes", g.nodes},
                       {"unknowns", g.unknowns},
                       {"iterations", g.iterations},
                       {"relative_residual", g.relative_residual}});
    m["grids"] = grids;
  } else {
    m["description"] = "Poisson surface reconstruction (CGAL), Delaunay refinement";
    m["sample_mm"] = r.options.sample_mm;
  }
  m["vertices"] = r.vertices;
  m["triangles"] = r.triangles;
  m["seconds"] = r.seconds;
  return m;
}

void CheckMeshFile(const fs::path& mesh) {
  std::string ext = mesh.extension().string();
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  SHERD_CHECK_INPUT(ext == ".ply" || ext == ".stl" || ext == ".obj", mesh.string(),
                    ": a mesh is written as .ply, .stl or .obj");  // before the work, not after
}

MeshReport MeshModel(const PointCloud& model, const RegisterOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  MeshReport r;
  r.file = o.mesh;
  r.options = o.poisson;
  const TriangleMesh mesh = PoissonMesh(model, o.poisson, &r.solver);
  WriteMesh(o.mesh, mesh);
  r.vertices = mesh.vertices.size();
  r.triangles = mesh.triangles.size();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

void WriteReportBeside(const fs::path& model, const json& report) {
  fs::path file = model;
  file.replace_extension(".json");
  WriteFileAtomically(file, report.dump(2) + "\n");
}

json RegistrationReport::ToJson() const {
  json r = {{"format", "sherd-registration/1"}, {"units", "mm"}, {"model", model.filename().string()}, {"frame", "object"}};
  r["sessions"] = json::array();
  for (const auto& s : sessions) r["sessions"].push_back(SessionReport(s));
  if (join) r["join"] = JoinReport(*join);
  r["exposure"] = ExposureJson(exposure);
  r["fusion"] = {{"cell_mm", fusion_cell_mm}, {"input_points", fusion.input_points}, {"points", fusion.output_points}};
  if (mesh) r["mesh"] = MeshJson(*mesh);
  r["seconds"] = seconds;
  return r;
}

json ExposureJson(const ExposureResult& e) {
  return {{"view_gains", e.gain}, {"view_pairs", e.view_pairs}, {"residual_log", e.residual}};
}

RegistrationReport RegisterSession(const fs::path& dir, const fs::path& out_model, const RegisterOptions& o) {
  return RegisterSessions({dir}, out_model, o);
}

RegistrationReport RegisterSessions(const std::vector<fs::path>& dirs, const fs::path& out_model,
                                    const RegisterOptions& o) {
  SHERD_CHECK_INPUT(dirs.size() == 1 || dirs.size() == 2, "register takes one or two sessions, not ", dirs.size());
  const auto t0 = std::chrono::steady_clock::now();
  if (out_model.has_parent_path()) fs::create_directories(out_model.parent_path());
  ProgressBar bar("register", o.quiet);
  if (!o.mesh.empty()) {
    CheckMeshFile(o.mesh);
    if (o.mesh.has_parent_path()) fs::create_directories(o.mesh.parent_path());
  }
  const long steps = (dirs.size() == 1 ? 2 : 4) + (o.mesh.empty() ? 0 : 1);
  RegistrationReport r;
  r.model = out_model;
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    bar.Update(long(k), steps, Cat("session ", k + 1, ": pairwise ICP and pose graph"));
    r.sessions.push_back(RegisterOneSession(dirs[k], o));
  }
  std::vector<PointCloud> all = std::move(r.sessions[0].views);
  if (r.sessions.size() == 2) {
    bar.Update(2, steps, "joining the sessions (FPFH + RANSAC, ICP)");
    const PointCloud a = FuseViews(all, {.cell_mm = 1.0}), b = FuseViews(r.sessions[1].views, {.cell_mm = 1.0});
    r.join = JoinModels(b, a, o);
    for (PointCloud& v : r.sessions[1].views) {
      TransformCloud(&v, r.join->target_from_source);
      all.push_back(std::move(v));
    }
  }
  for (auto& s : r.sessions) s.views.clear();
  bar.Update(long(dirs.size()) * 2 - 1, steps, "fusing");
  r.exposure = NormaliseExposure(&all, o.exposure);
  r.fusion_cell_mm = o.fusion.cell_mm;
  const PointCloud model = FuseViews(all, o.fusion, &r.fusion);
  WritePly(out_model, model);
  if (!o.mesh.empty()) {
    bar.Update(steps - 1, steps, "Poisson surface");
    r.mesh = MeshModel(model, o);
  }
  bar.Finish();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  WriteReportBeside(out_model, r.ToJson());
  return r;
}

}  // namespace sherd
