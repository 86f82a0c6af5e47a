// SPDX-License-Identifier: GPL-3.0-or-later
// `sherd register SCAN.ply ...`: scans of the built-in stone taken on the virtual rig from
// viewpoints all round it, above and below (not turntable steps), each written as a plain
// PLY file in its own frame under a random motion, some in metres, with a scan of another
// object (the sherd) among them. Registered with no prior, against the truth: every scan of
// the stone placed, poses, the model's distance to the true surface; the other object's
// scan reported, not forced in. Then the same scans from the poses of that run, and the
// command line's exit status and report.
#include "host/registration/register_scans.h"

#include <gtest/gtest.h>

#include <random>

#include "common/base/error.h"
#include "common/base/json_util.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/mesh_distance.h"
#include "host/synthetic/scan_pieces.h"
#include "host/synthetic/viewpoint_scans.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

Rigid3d RandomMotion(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  Rigid3d m = Rigid3d::Identity();
  m.linear() = Eigen::AngleAxisd(std::uniform_real_distribution<double>(0, M_PI)(rng),
                                 Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized())
                   .toRotationMatrix();
  m.translation() = 300 * Eigen::Vector3d(g(rng), g(rng), g(rng));
  return m;
}

struct ScanSet {
  fs::path dir;
  std::vector<fs::path> files;
  std::vector<Rigid3d> object_from_file;  // the truth, per scan of the stone (file frame in mm)
  std::vector<bool> metres;
  TriangleMesh stone;
};

// Ten scans of the stone from above and below, every third one written in metres, and one scan
// of the sherd (another object) last. Made once for the suite.
const ScanSet& Scans() {
  static const ScanSet set = [] {
    ScanSet s;
    s.dir = testing::ScratchDir("register_scans");
    fs::remove_all(s.dir);
    fs::create_directories(s.dir);
    const ObjectScene stone = MakeObjectScene("builtin:stone", {.platter = false});
    s.stone = *stone.mesh;
    const VirtualRigModel rig = VirtualRigModel::Default();
    const BoundingBox b = s.stone.ToPointCloud().Bounds();
    const Eigen::Vector3d centre = (0.5 * (b.min + b.max)).cast<double>();
    const auto views = ViewpointsAround(centre, 10, 400, -60, 5);
    std::mt19937 rng(11);
    auto write = [&](const ObjectScene& scene, const Rigid3d& object_from_camera, int k, bool metres) {
      PointCloud c = ScanFromViewpoint(scene, rig, object_from_camera, std::uint64_t(100 + k));
      const Rigid3d file_from_camera = RandomMotion(rng);
      TransformCloud(&c, file_from_camera);
      if (metres)
        for (auto& p : c.positions) p *= 0.001f;
      s.files.push_back(s.dir / Cat("scan_", k, ".ply"));
      WritePly(s.files.back(), c);
      return object_from_camera * file_from_camera.inverse();
    };
    for (int k = 0; k < int(views.size()); ++k) {
      s.metres.push_back(k % 3 == 1);
      s.object_from_file.push_back(write(stone, views[std::size_t(k)], k, s.metres.back()));
    }
    const ObjectScene sherd = MakeObjectScene("builtin:sherd", {.platter = false});
    const BoundingBox sb = sherd.mesh->ToPointCloud().Bounds();
    write(sherd, ViewpointsAround((0.5 * (sb.min + sb.max)).cast<double>(), 1, 400, 60, 9)[0], 10, false);
    return s;
  }();
  // The scratch folder goes when the program ends (all the cases share it).
  static const struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
  } cleanup{set.dir};
  return set;
}

struct Registered {
  ScanRegistrationReport report;
  PointCloud model;
};

const Registered& Registration() {
  static const Registered r = [] {
    Registered out;
    const fs::path model = Scans().dir / "model.ply";
    RegisterOptions o;
    o.quiet = true;
    out.report = RegisterScanFiles(Scans().files, model, o, {});
    out.model = ReadPly(model).cloud;
    return out;
  }();
  return r;
}

TEST(RegisterScans, PlacesEveryScanOfTheObjectAndReportsTheOther) {
  const auto& r = Registration().report;
  const std::size_t n = Scans().object_from_file.size();
  ASSERT_EQ(r.inputs.size(), n + 1);
  for (std::size_t k = 0; k < n; ++k) EXPECT_TRUE(r.multiway.placed[k]) << "scan " << k << ": " << r.multiway.why_not[k];
  EXPECT_FALSE(r.multiway.placed[n]);
  EXPECT_NE(r.multiway.why_not[n].find("overlaps no other scan"), std::string::npos) << r.multiway.why_not[n];
  for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(r.inputs[k].units.name, Scans().metres[k] ? "m" : "mm") << "scan " << k;
  const json j = ReadJsonFile(Scans().dir / "model.json");
  EXPECT_EQ(j["scans"].size(), n + 1);
  EXPECT_FALSE(j["scans"][n]["placed"].get<bool>());
  EXPECT_TRUE(j["scans"][n].contains("why_not_placed"));
  EXPECT_TRUE(j["scans"][0].contains("model_from_scan"));
  std::cerr << "multiway: " << r.multiway.pairs_tried << " pairs, " << r.multiway.seconds << " s; spacing "
            << r.multiway.scale.spacing_mm << " mm, voxel " << r.multiway.global.voxel_mm << " mm\n";
}

TEST(RegisterScans, PosesMatchTheTruth) {
  const auto& r = Registration().report;
  const ScanSet& s = Scans();
  std::vector<Rigid3d> est, truth;
  for (std::size_t k = 0; k < s.object_from_file.size(); ++k) {
    ASSERT_TRUE(r.multiway.placed[k]);
    est.push_back(r.multiway.model_from_scan[k]);
    truth.push_back(s.object_from_file[k]);
  }
  const PoseErrors e = ComparePoses(est, truth);
  std::cerr << "pose error: max " << e.max_rotation_deg << " deg, " << e.max_translation_mm << " mm; mean "
            << e.mean_rotation_deg << " deg, " << e.mean_translation_mm << " mm\n";
  EXPECT_LE(e.max_rotation_deg, 0.05);
  EXPECT_LE(e.max_translation_mm, 0.2);
}

TEST(RegisterScans, TheModelLiesOnTheTrueSurface) {
  const auto& reg = Registration();
  const ScanSet& s = Scans();
  const int ref = reg.report.multiway.reference;
  ASSERT_GE(ref, 0);
  // The model is in the reference scan's frame: back to the object's through the truth.
  const Rigid3d object_from_model = s.object_from_file[std::size_t(ref)];
  PointCloud model = reg.model;
  TransformCloud(&model, object_from_model);
  const MeshDistance distance(s.stone);
  const SurfaceErrorStats e = SummariseErrors(distance.Distances(model.positions), 0.5);
  std::cerr << "model: " << e.points << " points, RMS " << e.rms_mm << " mm, max " << e.max_mm << " mm, "
            << e.beyond << " beyond 0.5 mm\n";
  EXPECT_LE(e.rms_mm, 0.08);
  EXPECT_LT(double(e.beyond), 0.01 * double(e.points));
}

// The report's poses given back as the prior (for five of the stone's scans and the other
// object's, found by file name): the same poses, and the other object still left out (the
// poses keep it apart from the stone).
TEST(RegisterScans, APreviousRunsPosesAreAPrior) {
  const auto& first = Registration().report;
  const std::vector<std::size_t> picked = {0, 1, 2, 3, 4, Scans().files.size() - 1};
  std::vector<fs::path> inputs;
  for (std::size_t k : picked) inputs.push_back(Scans().files[k]);
  ScanFileOptions f;
  f.poses = Scans().dir / "model.json";
  RegisterOptions o;
  o.quiet = true;
  const auto again = RegisterScanFiles(inputs, Scans().dir / "again.ply", o, f);
  for (std::size_t k = 0; k + 1 < picked.size(); ++k) {
    ASSERT_TRUE(again.multiway.placed[k]) << "scan " << picked[k] << ": " << again.multiway.why_not[k];
    const Rigid3d d = first.multiway.model_from_scan[picked[k]].inverse() * again.multiway.model_from_scan[k];
    EXPECT_LT(RotationAngle(d) * 180 / M_PI, 0.01) << "scan " << picked[k];
    EXPECT_LT(d.translation().norm(), 0.05) << "scan " << picked[k];
  }
  EXPECT_FALSE(again.multiway.placed.back());
}

// A turntable scanner's raw views of the stone (eight 45 degree steps, each in the camera's
// frame as such a scanner writes them, no calibration): --turntable 45 pairs only
// neighbours up to two steps apart and checks their turn; all placed as the truth has it.
TEST(RegisterScans, TurntableViewsWithTheTurntablePrior) {
  const fs::path dir = Scans().dir / "turntable";
  fs::create_directories(dir);
  const ObjectScene stone = MakeObjectScene("builtin:stone", {.platter = false});
  const VirtualRigModel rig = VirtualRigModel::Default();
  std::vector<fs::path> files;
  std::vector<Rigid3d> object_from_camera;
  for (int k = 0; k < 8; ++k) {
    object_from_camera.push_back((rig.camera_from_turntable * RotZ(k * M_PI / 4)).inverse());
    files.push_back(dir / Cat("view_", k, ".ply"));
    WritePly(files.back(), ScanFromViewpoint(stone, rig, object_from_camera.back(), std::uint64_t(200 + k)));
  }
  RegisterOptions o;
  o.quiet = true;
  ScanFileOptions f;
  f.multiway.turntable_deg = 45;
  const auto r = RegisterScanFiles(files, dir / "model.ply", o, f);
  EXPECT_EQ(r.multiway.pairs_tried, 16);  // of 28
  ASSERT_EQ(r.placed(), 8);
  const PoseErrors e = ComparePoses(r.multiway.model_from_scan, object_from_camera);
  std::cerr << "turntable views: " << r.multiway.pairs_tried << " pairs in " << r.multiway.seconds << " s; max pose error "
            << e.max_rotation_deg << " deg, " << e.max_translation_mm << " mm\n";
  EXPECT_LE(e.max_rotation_deg, 0.05);
  EXPECT_LE(e.max_translation_mm, 0.2);
}

// A turntable session of the stone (eight views, from the rig's 20 degrees above the platter)
// with two of the scans from all round among plain files: the session takes part as one
// scan, its views registered from the rig's prior first; the scans land where the truth has
// them in the session's object frame.
TEST(RegisterScans, ASessionAmongThePlainScans) {
  const std::string scanner = FindScanner("");
  const fs::path session = Scans().dir / "session";
  try {
    RunProgram({scanner, "--quiet", "scan", "--rig", "sim", "--object", "builtin:stone", "--views", "8", "--out",
                session.string()},
               "the virtual rig's scan");
  } catch (const InputError& e) {  // a host-only build has no sherd-scan
    GTEST_SKIP() << e.what();
  }
  const std::vector<std::size_t> picked = {2, 7};
  std::vector<fs::path> inputs = {session};
  for (std::size_t k : picked) inputs.push_back(Scans().files[k]);
  RegisterOptions o;
  o.quiet = true;
  const auto r = RegisterScanFiles(inputs, Scans().dir / "mixed.ply", o, {});
  ASSERT_EQ(r.placed(), 3) << r.multiway.why_not[1] << " / " << r.multiway.why_not[2];
  EXPECT_TRUE(r.inputs[0].session);
  ASSERT_EQ(r.sessions.size(), 1u);
  // The session's frame is the rig's object frame, the truth's.
  const Rigid3d object_from_model = r.multiway.model_from_scan[0].inverse();
  for (std::size_t k = 0; k < picked.size(); ++k) {
    const Rigid3d e = Scans().object_from_file[picked[k]].inverse() * object_from_model * r.multiway.model_from_scan[k + 1];
    std::cerr << "scan " << picked[k] << " against the session: " << RotationAngle(e) * 180 / M_PI << " deg, "
              << e.translation().norm() << " mm\n";
    EXPECT_LT(RotationAngle(e) * 180 / M_PI, 0.05);
    EXPECT_LT(e.translation().norm(), 0.2);
  }
}

TEST(RegisterScans, CommandLine) {
  const std::string exe = SHERD_SHERD_EXE;
  const auto& files = Scans().files;
  const fs::path out = Scans().dir / "cli" / "model.ply";
  // Three overlapping scans, one in metres, written without normals (as range scanners
  // write them): placed, the units told, the normals estimated.
  std::string bare;
  for (std::size_t k : {0, 1, 3}) {
    PointCloud c = ReadPly(files[k]).cloud;
    c.normals.clear();
    const fs::path f = Scans().dir / Cat("bare_", k, ".ply");
    WritePly(f, c);
    bare += " " + f.string();
  }
  const fs::path mesh = Scans().dir / "cli" / "mesh.ply";
  auto r = testing::RunCommand(exe + " register" + bare + " --out " + out.string() + " --mesh " + mesh.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GT(ReadMesh(mesh).triangles.size(), 10000u);
  EXPECT_NE(r.output.find("read in m"), std::string::npos) << r.output;
  const json j = ReadJsonFile(Scans().dir / "cli" / "model.json");
  EXPECT_EQ(j["scans"][1]["unit"], "m");
  EXPECT_TRUE(j["scans"][2]["placed"].get<bool>());
  EXPECT_EQ(j["scans"][0]["normals"], "estimated");
  {  // estimated facing out of the stone, whatever frame each file is in
    const PointCloud model = ReadPly(out).cloud;
    Eigen::Vector3f centre = Eigen::Vector3f::Zero();
    for (const auto& p : model.positions) centre += p / float(model.size());
    long outward = 0;
    for (std::size_t i = 0; i < model.size(); ++i) outward += model.normals[i].dot(model.positions[i] - centre) > 0;
    EXPECT_GT(double(outward), 0.9 * double(model.size()));
  }
  // The stone and the sherd: nothing to join, exit 1 naming the scans left out.
  r = testing::RunCommand(exe + " register " + files[0].string() + " " + files.back().string() + " --out " + out.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("not placed"), std::string::npos) << r.output;
  // One scan is bad usage, as is a unit it does not know.
  r = testing::RunCommand(exe + " register " + files[0].string() + " --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  r = testing::RunCommand(exe + " register " + files[0].string() + " " + files[1].string() + " --units inch --out " +
                          out.string());
  EXPECT_EQ(r.status, 2) << r.output;
}

}  // namespace
}  // namespace sherd
