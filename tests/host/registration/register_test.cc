// SPDX-License-Identifier: GPL-3.0-or-later
// `sherd register` on the default 24-view scan of the amphora, against the virtual rig's
// truth: poses, the fused model's distance to the true surface, and how much of the
// surface the rig can see ends up in the model; then the same from a prior off by 3
// degrees and 5 mm per view.
#include "host/registration/register.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <numeric>
#include <random>

#include "common/base/file_util.h"
#include "common/geometry/knn.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/builtin_objects.h"
#include "common/sim/mesh_distance.h"
#include "common/sim/scene.h"
#include "common/sl/calibration.h"
#include "device/scan.h"
#include "tests/cli_util.h"
#include "tests/device/default_session.h"
#include "tests/common/sim/paint_checks.h"
#include "tests/host/meshing/mesh_checks.h"
#include "tests/host/registration/perturbation.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Points spread evenly over the true surface, each with its normal.
PointCloud SampleSurface(const TriangleMesh& m, int count, std::mt19937& rng) {
  std::vector<double> area;
  for (const auto& t : m.triangles)
    area.push_back(double((m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm()));
  std::discrete_distribution<std::size_t> pick(area.begin(), area.end());
  std::uniform_real_distribution<float> u(0, 1);
  PointCloud c;
  for (int i = 0; i < count; ++i) {
    const auto& t = m.triangles[pick(rng)];
    float s = u(rng), r = u(rng);
    if (s + r > 1) s = 1 - s, r = 1 - r;
    const Eigen::Vector3f a = m.vertices[t[0]], b = m.vertices[t[1]], d = m.vertices[t[2]];
    c.positions.push_back(a + s * (b - a) + r * (d - a));
    c.normals.push_back((b - a).cross(d - a).normalized());
  }
  return c;
}

// The part of the surface a structured-light rig can measure: seen by the camera and lit
// by the projector in at least one view, both within `max_incidence_deg` of the normal,
// above the crop over the platter.
PointCloud VisibleSurface(const PointCloud& samples, const TriangleMesh& mesh, const Calibration& cal,
                          const std::vector<Rigid3d>& camera_from_object, double max_incidence_deg, double min_z) {
  Scene scene;
  scene.AddMesh(mesh, Rigid3d::Identity(), Material{});
  scene.Commit();
  const CameraCalibration& cam = cal.cameras[0];
  const double min_cos = std::cos(max_incidence_deg * M_PI / 180);
  auto sees = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Eigen::Vector3d& eye,
                  const Rigid3d& device_from_object, const PinholeCamera& k) {
    const Eigen::Vector3d to_eye = eye - p;
    const double dist = to_eye.norm();
    if (n.dot(to_eye) < min_cos * dist) return false;
    Eigen::Vector2d px;
    if (!k.Project(device_from_object * p, &px) || !k.InImage(px)) return false;
    Ray ray;
    ray.origin = p;
    ray.direction = to_eye / dist;
    ray.tmin = 0.01;
    ray.tmax = dist;
    return !scene.Occluded(ray);
  };
  PointCloud out;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3d p = samples.positions[i].cast<double>(), n = samples.normals[i].cast<double>();
    if (p.z() < min_z) continue;
    for (const auto& c : camera_from_object) {
      const Rigid3d projector_from_object = cam.camera_from_projector.inverse() * c;
      if (sees(p, n, c.inverse().translation(), c, cam.intrinsics) &&
          sees(p, n, projector_from_object.inverse().translation(), projector_from_object, cal.projector)) {
        out.positions.push_back(samples.positions[i]);
        break;
      }
    }
  }
  return out;
}

struct ModelFigures {
  double rms_mm = 0, max_mm = 0, coverage = 0;
  long points = 0;
};

ModelFigures Measure(const PointCloud& model, const MeshDistance& truth, const PointCloud& visible) {
  const auto st = SummariseErrors(truth.Distances(model.positions), 0.5);
  const KnnIndex index(model.positions);
  long near = 0;
  for (const auto& p : visible.positions) {
    float d2 = 0;
    index.Nearest(p, &d2);
    near += d2 <= 0.25f;
  }
  return {st.rms_mm, st.max_mm, double(near) / double(visible.size()), st.points};
}

TEST(Register, TwentyFourViewsOfTheAmphoraMakeOneAccurateModel) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_register_test");
  fs::remove_all(dir);
  const fs::path session = sherd::testing::DefaultSession();

  const std::string exe = SHERD_SHERD_EXE;
  const auto run = sherd::testing::RunCommand(exe + " register " + session.string() + " --out " +
                                              (dir / "model" / "amphora.ply").string() + " --mesh " +
                                              (dir / "model" / "amphora_mesh.ply").string());
  ASSERT_EQ(run.status, 0) << run.output;
  const auto bytes = ReadFileBytes(dir / "model" / "amphora.json");
  const json report = json::parse(bytes.begin(), bytes.end());
  EXPECT_EQ(report["format"], "sherd-registration/1");
  ASSERT_EQ(report["sessions"].size(), 1u);
  const json& session_report = report["sessions"][0];
  EXPECT_EQ(session_report["views"].size(), 24u);
  EXPECT_LE(session_report["truth"]["max_rotation_error_deg"].get<double>(), 0.05);

  const Session s = ReadSession(session);
  const TriangleMesh mesh = ReadMesh(s.truth_mesh);
  const MeshDistance truth(mesh);
  std::vector<Rigid3d> true_camera_from_object, true_object_from_camera;
  for (const auto& v : s.views) {
    true_camera_from_object.push_back(*v.true_camera_from_object);
    true_object_from_camera.push_back(v.true_camera_from_object->inverse());
  }
  std::mt19937 rng(7);
  const PointCloud samples = SampleSurface(mesh, 300000, rng);
  const PointCloud visible = VisibleSurface(samples, mesh, s.calibration, true_camera_from_object, 75, 1.5);
  const PointCloud model = ReadPly(dir / "model" / "amphora.ply").cloud;
  const ModelFigures fig = Measure(model, truth, visible);
  // For the record, a looser "visible": anything the rig sees and lights at all (85 degrees).
  const PointCloud grazing = VisibleSurface(samples, mesh, s.calibration, true_camera_from_object, 85, 1.5);
  std::printf("of the surface seen and lit within 85 degrees (%zu samples), %.2f %% within 0.5 mm\n", grazing.size(),
              100 * Measure(model, truth, grazing).coverage);
  std::printf("exact prior: max rotation error %.4f deg, %ld model points, RMS %.4f mm, max %.3f mm, "
              "%.2f %% of %zu visible surface samples within 0.5 mm\n",
              session_report["truth"]["max_rotation_error_deg"].get<double>(), fig.points, fig.rms_mm, fig.max_mm,
              100 * fig.coverage, visible.size());
  EXPECT_LE(fig.rms_mm, 0.08);
  EXPECT_GE(fig.coverage, 0.98);
  ASSERT_TRUE(model.HasColors());
  sherd::testing::ExpectTrueColours(sherd::testing::MeasureColours(model.positions, model.colors, mesh), "model", 0.8);

  // The mesh: closed and manifold, and where the rig saw the surface, on it (0.011 mm RMS
  // with the screened mesher, 0.085 mm with CGAL's). (Where it did not, inside
  // the neck and under the foot, Poisson closes the surface as it can.)
  const TriangleMesh surface = ReadMesh(dir / "model" / "amphora_mesh.ply");
  EXPECT_TRUE(sherd::testing::Watertight(surface));
  const KnnIndex model_index(model.positions);
  std::vector<Eigen::Vector3f> seen;
  for (const auto& v : surface.vertices) {
    float d2 = 0;
    model_index.Nearest(v, &d2);
    if (d2 <= 1.0f) seen.push_back(v);
  }
  const auto mesh_st = SummariseErrors(truth.Distances(seen), 0.5);
  std::printf("mesh: %zu triangles, %zu of %zu vertices within 1 mm of the scan: RMS %.4f mm, max %.3f mm to the "
              "true surface\n", surface.triangles.size(), seen.size(), surface.vertices.size(), mesh_st.rms_mm,
              mesh_st.max_mm);
  EXPECT_GT(double(seen.size()), 0.8 * double(surface.vertices.size()));
  ASSERT_EQ(surface.colors.size(), surface.vertices.size()) << "the mesh keeps the model's colours";
  std::vector<Rgb> seen_colours;
  for (const auto& v : surface.vertices) {
    float d2 = 0;
    model_index.Nearest(v, &d2);
    if (d2 <= 1.0f) seen_colours.push_back(surface.colors[std::size_t(&v - surface.vertices.data())]);
  }
  sherd::testing::ExpectTrueColours(sherd::testing::MeasureColours(seen, seen_colours, mesh), "mesh", 0.8);
  EXPECT_LE(mesh_st.rms_mm, 0.03);
  EXPECT_EQ(report["mesh"]["method"], "screened");
  ASSERT_GE(report["mesh"]["grids"].size(), 3u);
  EXPECT_LE(report["mesh"]["grids"].back()["relative_residual"].get<double>(), 1e-3);
  const auto bad = sherd::testing::RunCommand(exe + " register " + session.string() + " --out " +
                                              (dir / "x" / "x.ply").string() + " --mesh x.ply --mesher cubes");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--mesher"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "x")) << "a refused command writes nothing";

  // The prior off by 3 degrees about a random axis through the object's middle and 5 mm,
  // for every view. No registration can know where the whole model sits, so view 0's
  // true pose fixes that (the gauge) before the model is measured.
  std::vector<PointCloud> views = ReadSessionViews(s);
  std::vector<Rigid3d> prior;
  for (const auto& t : true_object_from_camera) prior.push_back(sherd::testing::Perturbation(rng, 3, 5) * t);
  const MultiviewResult mv = RegisterViews(views, prior);
  const PoseErrors before = ComparePoses(prior, true_object_from_camera);
  const PoseErrors after = ComparePoses(mv.object_from_camera, true_object_from_camera);
  const Rigid3d gauge = true_object_from_camera[0] * mv.object_from_camera[0].inverse();
  for (std::size_t k = 0; k < views.size(); ++k) {
    const Rigid3d t = gauge * mv.object_from_camera[k];
    for (auto& p : views[k].positions) p = (t * p.cast<double>()).cast<float>();
    for (auto& n : views[k].normals) n = (t.linear() * n.cast<double>()).cast<float>();
  }
  const ModelFigures pfig = Measure(FuseViews(views), truth, visible);
  std::printf("perturbed prior (max %.2f deg, %.1f mm off): max rotation error %.4f deg, translation %.4f mm; "
              "RMS %.4f mm, %.2f %% within 0.5 mm\n",
              before.max_rotation_deg, before.max_translation_mm, after.max_rotation_deg, after.max_translation_mm,
              pfig.rms_mm, 100 * pfig.coverage);
  EXPECT_GT(before.max_rotation_deg, 3);
  EXPECT_LE(after.max_rotation_deg, 0.05);
  EXPECT_LE(pfig.rms_mm, 0.08);
  EXPECT_GE(pfig.coverage, 0.98);

  // Exposure: each view's colours off by its own factor, up to 20 % (their logs summing
  // to 0), as an auto-exposing camera leaves them; normalising finds the factors again and
  // the fused colours are true once more.
  std::uniform_real_distribution<double> log_gain(-0.18, 0.18);
  std::vector<double> applied(views.size());
  for (auto& g : applied) g = log_gain(rng);
  const double mean_log = std::accumulate(applied.begin(), applied.end(), 0.0) / double(applied.size());
  for (std::size_t k = 0; k < views.size(); ++k) {
    applied[k] = std::exp(applied[k] - mean_log);
    for (auto& c : views[k].colors)
      for (auto& ch : c) ch = std::uint8_t(std::lround(std::min(255.0, ch * applied[k])));
  }
  const ExposureResult exposure = NormaliseExposure(&views);
  double worst = 0;
  for (std::size_t k = 0; k < views.size(); ++k) worst = std::max(worst, std::abs(std::log(exposure.gain[k] * applied[k])));
  std::printf("exposure: %d view pairs, residual %.4f; gains recovered to %.2f %%\n", exposure.view_pairs,
              exposure.residual, 100 * worst);
  EXPECT_LE(worst, 0.01);
  const PointCloud normalised = FuseViews(views);
  sherd::testing::ExpectTrueColours(sherd::testing::MeasureColours(normalised.positions, normalised.colors, mesh), "normalised", 0.8);
  fs::remove_all(dir);
}

// The amphora scanned upright, then turned upside down (standing on its lip) and scanned
// again: nothing relates the two sessions' frames but the object itself.
TEST(Register, TwoSessionsUprightAndFlippedJoin) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_register_two_test");
  fs::remove_all(dir);
  fs::create_directories(dir);
  TriangleMesh flipped = MakeAmphora();
  for (auto& v : flipped.vertices) v = Eigen::Vector3f(v.x(), -v.y(), -v.z());  // half a turn about x
  for (auto& n : flipped.normals) n = Eigen::Vector3f(n.x(), -n.y(), -n.z());
  WritePly(dir / "flipped.ply", flipped);
  ScanOptions a, b;
  a.out = sherd::testing::DefaultSession();  // upright: the default scan
  b.object = (dir / "flipped.ply").string();
  b.out = dir / "flipped";
  b.rig.views = 12;  // the second session need not be as dense: it is joined, not measured alone
  ASSERT_EQ(Scan(b).status, "complete");

  const std::string exe = SHERD_SHERD_EXE;
  const auto run = sherd::testing::RunCommand(exe + " register " + a.out.string() + " " + b.out.string() + " --out " +
                                              (dir / "model.ply").string());
  ASSERT_EQ(run.status, 0) << run.output;
  const auto bytes = ReadFileBytes(dir / "model.json");
  const json report = json::parse(bytes.begin(), bytes.end());
  ASSERT_EQ(report["sessions"].size(), 2u);
  const Rigid3d a_from_b = TransformFromJson(report["join"]["a_from_b"], "a_from_b");

  // The truth: the same mesh in both sessions' object frames, vertex for vertex.
  const TriangleMesh ma = ReadMesh(ReadSession(a.out).truth_mesh), mb = ReadMesh(ReadSession(b.out).truth_mesh);
  ASSERT_EQ(ma.vertices.size(), mb.vertices.size());
  std::vector<Eigen::Vector3f> pa, pb;
  for (int k = 0; k < 1000; ++k) {
    const std::size_t i = std::size_t(k) * (ma.vertices.size() / 1000);
    pa.push_back(ma.vertices[i]), pb.push_back(mb.vertices[i]);
  }
  const Rigid3d true_a_from_b = FitRigid(pb, pa);
  const Rigid3d error = true_a_from_b.inverse() * a_from_b;
  const double rot = RotationAngle(error) * 180 / M_PI;
  const MeshDistance truth(ma);
  const auto st = SummariseErrors(truth.Distances(ReadPly(dir / "model.ply").cloud.positions), 0.5);
  std::printf("two sessions: join rotation error %.4f deg, translation %.4f mm (RANSAC %d inliers of %d matches); "
              "joint model %ld points, RMS %.4f mm to the true surface\n",
              rot, error.translation().norm(), report["join"]["global"]["inliers"].get<int>(),
              report["join"]["global"]["matches"].get<int>(), st.points, st.rms_mm);
  EXPECT_LE(rot, 0.1);
  EXPECT_LE(error.translation().norm(), 0.2);
  EXPECT_LE(st.rms_mm, 0.08);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sherd
