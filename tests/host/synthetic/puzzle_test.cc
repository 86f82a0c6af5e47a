// SPDX-License-Identifier: GPL-3.0-or-later
// `sherd puzzle`: the real cake of Huang et al. (pieces stored assembled) moved apart. The
// truth must put every moved piece back onto its original vertices, the neighbours must be
// the pieces that touch, and bad input is refused naming the file. Two pieces that do not
// touch, spliced in the files' own units, are reported as nothing credible.
#include "host/synthetic/puzzle.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "common/base/error.h"
#include "common/base/json_util.h"
#include "common/geometry/transform.h"
#include "common/io/obj.h"
#include "host/splicing/splice.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kCake = fs::path(SHERD_DATA) / "huang2006_cake";

TEST(Puzzle, TheTruthPutsEveryMovedPieceBack) {
  ASSERT_TRUE(fs::exists(kCake / "cake_part04.obj")) << kCake << ": the real test data is missing";
  const fs::path dir = testing::ScratchDir("puzzle_cake");
  fs::remove_all(dir);
  const json truth = WritePuzzle(ExpandFragmentPaths({kCake.string()}), dir, {.seed = 5});
  ASSERT_EQ(truth["fragments"].size(), 8u);
  EXPECT_EQ(truth["units"], "input");
  std::map<std::string, std::set<std::string>> nb;
  for (const auto& f : truth["fragments"]) {
    const std::string name = f["name"];
    const TriangleMesh original = ReadMesh(kCake / (name + ".obj"));
    const TriangleMesh moved = ReadMesh(dir / f["file"].get<std::string>());
    ASSERT_EQ(moved.vertices.size(), original.vertices.size()) << name;
    EXPECT_EQ(moved.triangles.size(), original.triangles.size()) << name;
    const Rigid3d back = TransformFromJson(f["original_from_fragment"], name);
    double worst = 0, shift = 0;
    for (std::size_t i = 0; i < moved.vertices.size(); ++i) {
      worst = std::max(worst, (back * moved.vertices[i].cast<double>() - original.vertices[i].cast<double>()).norm());
      shift = std::max(shift, double((moved.vertices[i] - original.vertices[i]).norm()));
    }
    EXPECT_LT(worst, 1e-5) << name;  // float files of a cake 5.3 units across
    EXPECT_GT(shift, 0.1) << name;   // and it was moved
    for (const auto& n : f["neighbours"]) nb[name].insert(n.get<std::string>());
  }
  // Symmetric, none alone, and neither all nor none of the pairs (the pieces are a solid
  // broken in eleven, three missing: each touches a few).
  std::size_t pairs = 0;
  for (const auto& [name, set] : nb) {
    EXPECT_FALSE(set.empty()) << name;
    for (const auto& other : set) EXPECT_TRUE(nb[other].count(name)) << name << " - " << other;
    pairs += set.size();
  }
  EXPECT_GE(pairs / 2, 7u);  // a tree at least
  EXPECT_LT(pairs / 2, 20u);
  EXPECT_TRUE(fs::exists(dir / "truth" / "original.ply"));
  fs::remove_all(dir);
}

TEST(Puzzle, PiecesThatDoNotTouchAreReportedAsNothingCredible) {
  // Two pieces of the cake that share no break, spliced with the defaults in the files' own
  // units (the cake is 5.3 units across): nothing placed, and the report says so.
  const fs::path dir = testing::ScratchDir("puzzle_apart");
  fs::remove_all(dir);
  const json truth = WritePuzzle({kCake / "cake_part04.obj", kCake / "cake_part07.obj"}, dir / "set", {.seed = 2});
  ASSERT_TRUE(truth["fragments"][0]["neighbours"].empty());
  const SpliceResult r = Splice(ExpandFragmentPaths({(dir / "set").string()}));
  EXPECT_EQ(r.units, "input");
  EXPECT_LT(r.fragments[0].spacing_mm, 0.05);  // about 12 000 points a piece, not 1 "mm"
  ASSERT_EQ(r.matches.size(), 1u);
  EXPECT_FALSE(r.matches[0].credible);
  const json a = WriteSplice(r, dir / "out");
  EXPECT_EQ(a["units"], "input");
  EXPECT_EQ(a["excluded"].size(), 2u);
  std::ifstream html(dir / "out" / "report.html");
  const std::string report((std::istreambuf_iterator<char>(html)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("Nothing credible"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Puzzle, BadInputIsRefusedNamingTheFile) {
  const fs::path dir = testing::ScratchDir("puzzle_bad");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "broken.ply") << "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nend_header\n1\n";
  try {
    WritePuzzle({kCake / "cake_part04.obj", dir / "broken.ply"}, dir / "out");
    FAIL() << "a corrupt piece was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.ply"), std::string::npos) << e.what();
  }
  EXPECT_THROW(WritePuzzle({kCake / "cake_part04.obj"}, dir / "out"), InputError);
  EXPECT_THROW(WritePuzzle({kCake / "cake_part04.obj", kCake / "cake_part05.obj"}, dir / "out", {.touch_diagonals = 0}),
               InputError);
  fs::remove_all(dir);
}

TEST(Puzzle, CommandLine) {
  const std::string exe = SHERD_SHERD_EXE;
  const fs::path dir = testing::ScratchDir("puzzle_cli");
  fs::remove_all(dir);
  auto r = testing::RunCommand(exe + " puzzle " + kCake.string() + " --seed 4 --out " + dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("wrote 8 pieces"), std::string::npos) << r.output;
  EXPECT_EQ(ReadJsonFile(dir / "truth.json")["seed"].get<int>(), 4);
  r = testing::RunCommand(exe + " puzzle " + (dir / "missing").string() + " --out " + (dir / "bad").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("missing"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sherd
