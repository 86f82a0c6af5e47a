// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/synthetic/fracture.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/builtin_objects.h"
#include "common/sim/mesh_distance.h"
#include "common/sl/calibration.h"
#include "tests/cli_util.h"
#include "tests/host/meshing/mesh_checks.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = std::size_t(q * double(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

TEST(Fracture, ASherdBreaksIntoClosedPiecesWhoseBreaksMatch) {
  const TriangleMesh solid = MakeSherd();
  FractureOptions o;
  o.pieces = 4;
  o.seed = 3;
  const std::vector<Fragment> pieces = FractureMesh(solid, o);
  ASSERT_EQ(pieces.size(), 4u);
  const MeshDistance original(solid);
  double total = 0;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const TriangleMesh& m = pieces[p].mesh;
    // Closed; Surface Nets joins two sheets in one cell now and then (a non-manifold edge).
    EXPECT_TRUE(sherd::testing::Closed(m)) << "piece " << p;
    EXPECT_LT(sherd::testing::NonManifoldEdges(m), 0.005 * double(m.triangles.size())) << "piece " << p;
    EXPECT_GT(pieces[p].volume_mm3, 0.05 * SignedVolume(solid)) << "piece " << p;
    EXPECT_FALSE(pieces[p].neighbours.empty()) << "piece " << p;
    for (int q : pieces[p].neighbours) {
      const auto& back = pieces[std::size_t(q)].neighbours;
      EXPECT_NE(std::find(back.begin(), back.end(), int(p)), back.end()) << p << " - " << q;
    }
    total += pieces[p].volume_mm3;
  }
  EXPECT_NEAR(total, SignedVolume(solid), 0.03 * SignedVolume(solid));

  // Each piece's surface is either the original's (intact) or another piece's (the break).
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    TriangleMesh others;
    for (std::size_t q = 0; q < pieces.size(); ++q) {
      if (q == p) continue;
      const int base = int(others.vertices.size());
      others.vertices.insert(others.vertices.end(), pieces[q].mesh.vertices.begin(), pieces[q].mesh.vertices.end());
      for (const auto& t : pieces[q].mesh.triangles) others.triangles.push_back(t + Eigen::Vector3i::Constant(base));
    }
    const MeshDistance rest(others);
    const auto d_original = original.Distances(pieces[p].mesh.vertices);
    const auto d_rest = rest.Distances(pieces[p].mesh.vertices);
    std::vector<double> intact, fracture;
    for (std::size_t v = 0; v < d_original.size(); ++v)
      (d_original[v] <= o.voxel_mm ? intact : fracture).push_back(d_original[v] <= o.voxel_mm ? d_original[v] : d_rest[v]);
    ASSERT_GT(fracture.size(), 100u) << "piece " << p;
    EXPECT_LT(Quantile(intact, 0.95), 0.15) << "piece " << p;  // on the original surface (Surface Nets
    EXPECT_LE(Quantile(intact, 1.0), o.voxel_mm) << "piece " << p;  // rounds the crease at a break's edge)
    EXPECT_LT(Quantile(fracture, 0.95), 0.05) << "piece " << p;   // on a neighbour's break
    EXPECT_LT(Quantile(fracture, 1.0), 2 * o.voxel_mm) << "piece " << p;
  }
}

TEST(Fracture, WritesPiecesUnderRandomPosesWithTheirTruth) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_fracture_test");
  fs::remove_all(dir);
  FractureOptions o;
  o.pieces = 3;
  const json truth = WriteFractureSet("builtin:sherd", dir, o);
  ASSERT_EQ(truth["fragments"].size(), 3u);
  const TriangleMesh solid = ReadMesh(dir / "truth" / "original.ply");
  const MeshDistance original(solid);
  for (const auto& f : truth["fragments"]) {
    const TriangleMesh m = ReadMesh(dir / f["file"].get<std::string>());
    const Rigid3d original_from_fragment = TransformFromJson(f["original_from_fragment"], "truth");
    EXPECT_GT(original_from_fragment.translation().norm(), 1.0);  // really moved
    std::vector<Eigen::Vector3f> back;
    for (const auto& v : m.vertices) back.push_back((original_from_fragment * v.cast<double>()).cast<float>());
    long on_surface = 0;
    for (double d : original.Distances(back)) on_surface += d <= 0.25;
    EXPECT_GT(double(on_surface) / double(back.size()), 0.3) << f["file"];  // the intact faces come home
  }
  fs::remove_all(dir);
}

TEST(Fracture, SeedsDecideThePiecesAndBadInputIsNamed) {
  const TriangleMesh solid = MakeSherd();
  FractureOptions a, b;
  a.pieces = b.pieces = 3;
  b.seed = 2;
  const auto pa = FractureMesh(solid, a), pa2 = FractureMesh(solid, a), pb = FractureMesh(solid, b);
  EXPECT_EQ(pa[0].mesh.vertices, pa2[0].mesh.vertices);
  EXPECT_NE(pa[0].mesh.vertices.size(), pb[0].mesh.vertices.size());
  FractureOptions bad;
  bad.pieces = 1;
  EXPECT_THROW(FractureMesh(solid, bad), InputError);
  TriangleMesh open;
  open.vertices = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}};
  open.triangles = {{0, 1, 2}};
  EXPECT_THROW(FractureMesh(open), InputError);
  EXPECT_THROW(WriteFractureSet("builtin:sphere", sherd::testing::ScratchDir("sherd_fracture_bad"), a), InputError);
}

// Scanner-like clouds: partial, noisy, on the piece.
TEST(Fracture, ScanLikeCloudsArePartialNoisyAndOnThePiece) {
  const TriangleMesh solid = MakeSherd();
  FractureOptions o;
  o.pieces = 2;
  o.points = 20000;
  o.noise_mm = 0.05;
  const auto pieces = FractureMesh(solid, o);
  std::mt19937 rng(1);
  double coverage = 0;
  const PointCloud c = ScanLikeSample(pieces[0].mesh, o, rng, &coverage);
  EXPECT_EQ(c.size(), c.normals.size());
  EXPECT_GT(coverage, 0.3);
  EXPECT_LT(coverage, 0.95);  // three views never see all of a piece
  const MeshDistance piece(pieces[0].mesh);
  const auto st = SummariseErrors(piece.Distances(c.positions), 0.25);
  EXPECT_NEAR(st.rms_mm, 0.05, 0.01);
  EXPECT_EQ(st.beyond, 0);
}

TEST(Fracture, CommandLine) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_fracture_cli_test");
  fs::remove_all(dir);
  const std::string exe = SHERD_SHERD_EXE;
  // A mesh file of its own (a smaller sherd), so the intruders are pieces of builtin:sherd.
  fs::create_directories(dir);
  SherdOptions small;
  small.size_mm = 45, small.seed = 11;
  WritePly(dir / "source.ply", MakeSherd(small));
  auto r = sherd::testing::RunCommand(exe + " fracture " + (dir / "source.ply").string() +
                                      " --pieces 4 --drop 1 --intruders 2 --seed 5 --voxel 0.8 --out " + (dir / "set").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto bytes = ReadFileBytes(dir / "set" / "truth.json");
  const json truth = json::parse(bytes.begin(), bytes.end());
  EXPECT_EQ(truth["format"], "sherd-fracture/1");
  ASSERT_EQ(truth["fragments"].size(), 3u);  // 4 pieces, one dropped
  ASSERT_EQ(truth["dropped"].size(), 1u);
  ASSERT_EQ(truth["intruders"].size(), 2u);
  for (const auto& f : truth["fragments"]) EXPECT_TRUE(fs::exists(dir / "set" / f["file"].get<std::string>()));
  EXPECT_FALSE(fs::exists(dir / "set" / (truth["dropped"][0].get<std::string>() + ".ply")));
  for (const auto& f : truth["intruders"]) {
    EXPECT_EQ(f["source"], "builtin:sherd");
    EXPECT_GT(ReadMesh(dir / "set" / f["file"].get<std::string>()).triangles.size(), 100u);
  }
  r = sherd::testing::RunCommand(exe + " fracture builtin:sherd --pieces 3 --drop 2 --out " + (dir / "bad").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("drop"), std::string::npos) << r.output;
  r = sherd::testing::RunCommand(exe + " fracture builtin:plane --out " + (dir / "bad").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("builtin:plane"), std::string::npos) << r.output;
  r = sherd::testing::RunCommand(exe + " fracture " + (dir / "missing.ply").string() + " --out " + (dir / "bad").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("missing.ply"), std::string::npos) << r.output;

  // Scanning on the virtual rig (tests/host/scan_pieces_test.cc scans for real): a scanner
  // that is not there is named; scans/set.json keeps another set's sessions from being
  // taken for this one's; sampled points and scans exclude each other.
  const std::string scan = exe + " fracture " + (dir / "source.ply").string() + " --pieces 2 --voxel 0.8 --scan";
  r = sherd::testing::RunCommand(scan + " --scanner /nonexistent/sherd-scan --out " + (dir / "scanned").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("cannot run /nonexistent/sherd-scan"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "scanned" / "scans" / "set.json"));
  r = sherd::testing::RunCommand(scan + " --seed 2 --scanner /nonexistent/sherd-scan --out " +
                                 (dir / "scanned").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("scanned for another set"), std::string::npos) << r.output;
  r = sherd::testing::RunCommand(scan + " --points 1000 --out " + (dir / "bad").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("exclude each other"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sherd
