// SPDX-License-Identifier: GPL-3.0-or-later
// Splicing on the harder sets: the amphora in ten pieces, as meshes and as scanner-like
// point clouds, seven pieces as partial clouds, with two pieces missing, the sherd in
// seven and ten pieces, pieces scanned on the virtual rig, and two real
// fractures of Breaking Bad (a wine glass, a bottle) in their own units. Each takes tens of seconds, so they carry the `slow` label
// (release builds only).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "common/io/obj.h"
#include "common/io/ply.h"
#include "common/sim/mesh_distance.h"
#include "common/sl/calibration.h"
#include "host/registration/register.h"
#include "host/registration/session.h"
#include "host/splicing/splice.h"
#include "tests/cli_util.h"
#include "tests/host/splicing/splice_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(SpliceSets, ReassemblesTheAmphoraInTenPieces) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_amphora10");
  const json e = sherd::testing::SpliceAndEvaluate({"builtin:amphora", 10, 2}, dir);
  sherd::testing::ExpectSolved(e, 10);
  fs::remove_all(dir);
}

TEST(SpliceSets, ReassemblesScannerLikeCloudsOfTenPieces) {
  // The ten pieces as a scanner gives them: about 330 000 points each, seen from 40
  // sides (some hollows unseen), with 0.03 mm of noise along the normal, no triangles.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_clouds10");
  // The dense points' normals must be the file's own: the sample's, fitted over 16
  // neighbours on a rough break, left a mean splicing error of 0.20 mm here.
  const json e = sherd::testing::SpliceAndEvaluate({"builtin:amphora", 10, 2, 0, 0, 330000, 40}, dir);
  sherd::testing::ExpectSolved(e, 10);
  fs::remove_all(dir);
}

TEST(SpliceSets, ReassemblesPartialCloudsOfSevenPieces) {
  // Seven pieces of 200 000 points seen from 8 sides (90-100 % coverage). The piece with
  // the amphora's mouth needs its lip found intact through the noise: with a fixed
  // smoothness cut for narrow faces, it was left out.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_partial7");
  const json e = sherd::testing::SpliceAndEvaluate({"builtin:amphora", 7, 2, 0, 0, 200000, 8}, dir);
  sherd::testing::ExpectSolved(e, 7);
  fs::remove_all(dir);
}

TEST(SpliceSets, ReassemblesFourPiecesAsPartialClouds) {
  // The four-piece sets as a scanner gives them (8 sides, 0.03 mm noise): the amphora's
  // pieces of 100 000 points, the sherd's of 40 000.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_four_clouds");
  sherd::testing::ExpectSolved(sherd::testing::SpliceAndEvaluate({"builtin:amphora", 4, 2, 0, 0, 100000, 8}, dir), 4);
  sherd::testing::ExpectSolved(sherd::testing::SpliceAndEvaluate({"builtin:sherd", 4, 3, 0, 0, 40000, 8}, dir), 4);
  fs::remove_all(dir);
}

TEST(SpliceSets, ReassemblesPiecesScannedOnTheVirtualRig) {
  // As a conservator would: each of the amphora's four pieces laid on the platter, scanned
  // by sherd-scan over 12 views (the projector's occlusions, the camera's noise, the
  // platter hiding what it touches), registered, and the four clouds spliced.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_scanned");
  sherd::testing::Case scanned{"builtin:amphora", 4, 1};
  scanned.scan = true;
  scanned.scan_views = 12;
  const json e = sherd::testing::SpliceAndEvaluate(scanned, dir);
  sherd::testing::ExpectSolved(e, 4);
  const json truth = ReadJsonFile(dir / "set" / "truth.json");
  EXPECT_EQ(truth["representation"], "scans");
  for (const auto& f : truth["fragments"]) {
    const std::string name = f["name"].get<std::string>();
    EXPECT_TRUE(fs::exists(dir / "set" / "scans" / name / "session.json"));
    // Each wall piece stays registered over its 12 views, 30 degrees apart, from the rig's
    // exact prior. Between views that share little, registration's wide first stage used to
    // slide a wall along itself into a pose that paired more and was wrong: 4 degrees and
    // 15 mm off on one of these pieces, and no splice could use it.
    const json registered = ReadJsonFile(dir / "set" / "scans" / (name + ".json"))["sessions"][0]["truth"];
    EXPECT_LT(registered["max_rotation_error_deg"].get<double>(), 0.05) << name << registered;
    EXPECT_LT(registered["max_translation_error_mm"].get<double>(), 0.2) << name << registered;
    EXPECT_GT(f["coverage"].get<double>(), 0.5);  // 0.87 - 0.97 measured
    EXPECT_LT(f["coverage"].get<double>(), 1.0);
    // The cloud lies on the piece's own mesh where truth.json says.
    const MeshDistance mesh(ReadMesh(dir / "set" / f["mesh"].get<std::string>()));
    const Rigid3d mesh_from_fragment = TransformFromJson(f["mesh_from_fragment"], "truth.json");
    PointCloud cloud = ReadPointCloud(dir / "set" / f["file"].get<std::string>());
    TransformCloud(&cloud, mesh_from_fragment);
    std::vector<double> d = mesh.Distances(cloud.positions);
    std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
    EXPECT_LT(d[d.size() / 2], 0.05) << f["name"];
  }
  fs::remove_all(dir);
}

TEST(SpliceSets, ReassemblesASherdInSevenAndInTenPieces) {
  // An 8 mm wall in small pieces (1 000 - 2 500 sample points at 1 mm): a break face is
  // about as wide as the walls, so only its roughness along its length tells it from them.
  // Before small faces had to be smooth too, 6 of 7 and 6 of 10 were placed.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_sherd710");
  sherd::testing::ExpectSolved(sherd::testing::SpliceAndEvaluate({"builtin:sherd", 7, 2}, dir), 7);
  // Ten pieces, three seeds. Such small pieces are sampled at 0.8 mm; at 1 mm seed 2 was
  // solved less well (0.45 deg), seed 1 placed 8 and seed 3 placed one wrong (before the
  // features every pair of a smooth face shares stopped voting, host/splicing/ppf.h).
  double fine_deg = 0;
  for (unsigned seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const json e = sherd::testing::SpliceAndEvaluate({"builtin:sherd", 10, seed}, dir);
    sherd::testing::ExpectSolved(e, 10);
    fine_deg = e["rotation_rmse_deg"].get<double>();
  }
  // The last set again (seed 3), at 1 mm: placed, but with twice the rotation error.
  SpliceOptions coarse;
  coarse.small_points = 0;
  const json e = sherd::testing::SpliceAndEvaluate({"builtin:sherd", 10, 3}, dir, coarse, true);
  EXPECT_GT(e["rotation_rmse_deg"].get<double>(), 1.5 * fine_deg) << "seed 3 at 1 mm";
  fs::remove_all(dir);
}

TEST(SpliceSets, ReassemblesASherdFromPartialClouds) {
  // The sherd's seven pieces as a scanner gives them: 60 000 points each, seen from 8
  // sides, 0.03 mm of noise.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_sherd_clouds");
  sherd::testing::ExpectSolved(sherd::testing::SpliceAndEvaluate({"builtin:sherd", 7, 2, 0, 0, 60000, 8}, dir), 7);
  // Ten pieces of 40 000 points. One side of fragment_00's break with fragment_09 was not
  // seen; fragment_09's face there lies between fragment_00's walls, which was taken for a
  // collision (at 1 mm: fragment_09 left out) until the edges of unscanned patches were
  // told from the surface.
  sherd::testing::ExpectSolved(sherd::testing::SpliceAndEvaluate({"builtin:sherd", 10, 2, 0, 0, 40000, 8}, dir), 10);
  fs::remove_all(dir);
}

TEST(SpliceSets, PlacesTheRestWithTwoPiecesMissing) {
  // Seven pieces with two left out of the set: the five left are all placed, as one
  // component. Fragment_00's one sizeable break with a piece still there (fragment_02)
  // is a strip across the wall, which the break edges find only since each edge's wall
  // normal is taken on the near face of the wall alone.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_dropped");
  const json e = sherd::testing::SpliceAndEvaluate({"builtin:amphora", 7, 2, 0, 2}, dir);
  sherd::testing::ExpectSolved(e, 5);
  EXPECT_EQ(ReadJsonFile(dir / "out" / "assembly.json")["components"].get<int>(), 1);
  fs::remove_all(dir);
}

TEST(SpliceSets, FillsTheGapTwoMissingPiecesLeave) {
  // Seed 3, two pieces missing: fragment_00 meets each of its placed neighbours over too
  // little for a pairwise match, and is placed only against the open breaks of the group
  // the others form. Without that second chance it is left out -- nothing placed wrong.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_gap");
  const sherd::testing::Case c{"builtin:amphora", 7, 3, 0, 2};
  SpliceOptions without;
  without.assembly.fill_gaps = false;
  const json alone = sherd::testing::SpliceAndEvaluate(c, dir, without);
  EXPECT_EQ(alone["placed"].get<int>(), 4);
  EXPECT_DOUBLE_EQ(alone["adjacency_precision"].get<double>(), 1.0);
  const json e = sherd::testing::SpliceAndEvaluate(c, dir, {}, true);
  sherd::testing::ExpectSolved(e, 5);
  const json a = ReadJsonFile(dir / "out" / "assembly.json");
  ASSERT_EQ(a["gap_fills"].size(), 1u);
  EXPECT_EQ(a["gap_fills"][0]["fragment"], "fragment_00");
  EXPECT_FALSE(a["gap_fills"][0]["touches"].empty());
  fs::remove_all(dir);
}

// A real pair of Breaking Bad (unit-normalised, no units) spliced with the defaults, in
// its own units: the rotation error and the mean distance between where obj1's points are
// put and where they belong (over the points, not about the file's origin).
struct PairError {
  double rotation_deg = 180, mean_units = 1e9;
  bool credible = false;
  std::string units;
};

PairError SpliceRealPair(const std::string& name) {
  // The real data sets are read where they are kept, never copied into the tree.
  const fs::path data = fs::path(SHERD_DATA) / name;
  EXPECT_TRUE(fs::exists(data / "solution.json")) << data << ": the real test data is missing (SHERD_DATA_DIR)";
  const SpliceResult r = Splice({data / "obj1_challenge.ply", data / "obj2_challenge.ply"});
  PairError e;
  e.units = r.units;
  if (r.matches.size() != 1) return e;
  const PairMatch& m = r.matches[0];
  e.credible = m.credible && r.assembly.components == 1;
  // T moved obj2 from obj1's frame into its file's: it is obj2_from_obj1 (the README: the
  // truth is T^-1 = obj1_from_obj2, not the file's GT field).
  const json solution = ReadJsonFile(data / "solution.json");
  Eigen::Matrix4d t;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) t(i, j) = solution["T"][std::size_t(i)][std::size_t(j)].get<double>();
  const Rigid3d err = Rigid3d(t).inverse() * m.b_from_a;
  const PointCloud& obj1 = r.fragments[0].input;
  double moved = 0;
  for (const auto& p : obj1.positions) moved += (err * p.cast<double>() - p.cast<double>()).norm();
  e.mean_units = moved / double(obj1.size());
  e.rotation_deg = RotationAngle(err) * 180 / M_PI;
  std::printf("%s: rotation error %.4f deg, mean point error %.6f units, spacing %.5f units\n", name.c_str(),
              e.rotation_deg, e.mean_units, r.fragments[0].spacing_mm);
  return e;
}

TEST(SpliceSets, MatchesTheRealPairsInTheirOwnUnits) {
  // The wine glass: a thin wall; the bottle: a shell about 0.01 units thick, whose smooth
  // break passes for intact surface on one side (found by the whole-fragment retry).
  // AAFR reports 2.12 deg and 0.039 units on the bottle.
  for (const char* name : {"breakingbad_wineglass_5", "drinkbottle_fractured_62"}) {
    const PairError e = SpliceRealPair(name);
    EXPECT_EQ(e.units, "input") << name;
    EXPECT_TRUE(e.credible) << name;
    EXPECT_LT(e.rotation_deg, 1.0) << name;  // the bars: 1 deg, 0.01 units
    EXPECT_LT(e.mean_units, 0.01) << name;
  }
}

}  // namespace
}  // namespace sherd
