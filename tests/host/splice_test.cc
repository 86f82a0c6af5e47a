// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splice.h"

#include <gtest/gtest.h>

#include "../cli_util.h"
#include "common/error.h"
#include "common/file_util.h"
#include "common/ply.h"
#include "host/evaluate.h"
#include "host/fracture.h"
#include "host/session.h"
#include "splice_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(Splice, ReassemblesTheAmphoraInFourPieces) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_amphora4");
  sherd::testing::ExpectSolved(sherd::testing::SpliceAndEvaluate({"builtin:amphora", 4, 1}, dir), 4);
  // The outputs: an assembly that names every file, a coloured PLY, a report with pictures.
  const json a = ReadJsonFile(dir / "out" / "assembly.json");
  EXPECT_EQ(a["format"], "sherd-assembly/1");
  EXPECT_EQ(a["fragments"].size(), 4u);
  EXPECT_TRUE(a["excluded"].empty());
  const PlyData ply = ReadPly(dir / "out" / "assembled.ply");
  EXPECT_TRUE(ply.cloud.HasColors());
  EXPECT_FALSE(ply.triangles.empty());
  const auto html = ReadFileBytes(dir / "out" / "report.html");
  const std::string text(html.begin(), html.end());
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("report/component0_view0.png"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "out" / "report" / "component0_view0.png"));
  fs::remove_all(dir);
}

TEST(Splice, ReassemblesTheAmphoraInSevenPieces) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_amphora7");
  const json e = sherd::testing::SpliceAndEvaluate({"builtin:amphora", 7, 2}, dir);
  sherd::testing::ExpectSolved(e, 7);
  // Candidate retrieval: the match scores rank true neighbours first better than paper 000's
  // method and than the k-means curvature-word baseline (its Table 2: 82.3 % against
  // 62.5 %). The set differs in its last bits from one compiler to another: 0.894 from GCC,
  // 0.931 from Clang.
  std::printf("retrieval mAP %.3f, k-means baseline %.3f\n", e["retrieval_map"].get<double>(),
              e["retrieval_map_kmeans"].get<double>());
  EXPECT_GT(e["retrieval_map"].get<double>(), 0.823);
  EXPECT_GT(e["retrieval_map"].get<double>(), e["retrieval_map_kmeans"].get<double>());
  fs::remove_all(dir);
}

TEST(Splice, LeavesOutPiecesOfAnotherObject) {
  // The seven pieces above with two pieces of a sherd among them: both stay out, and the
  // seven are placed as well as without them.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_intruders");
  const json e = sherd::testing::SpliceAndEvaluate({"builtin:amphora", 7, 2, 2}, dir);
  sherd::testing::ExpectSolved(e, 7);
  EXPECT_EQ(e["intruders"], 2);
  EXPECT_EQ(e["intruders_excluded"], 2);
  fs::remove_all(dir);
}

TEST(Splice, ReassemblesAThickSherdInFourPieces) {
  // Small pieces (about 3 000 sample points) of an 8 mm wall whose old edge is rough all
  // round. The set differs in its last bits from one compiler to another; before small
  // faces had to be smooth along their length (a break face here is as wide as the
  // walls), one piece's matches all failed on a Clang build.
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_sherd4");
  sherd::testing::ExpectSolved(sherd::testing::SpliceAndEvaluate({"builtin:sherd", 4, 3}, dir), 4);
  fs::remove_all(dir);
}

TEST(Splice, CommandLineAndBadInput) {
  const fs::path dir = sherd::testing::ScratchDir("sherd_splice_cli");
  fs::remove_all(dir);
  const std::string exe = SHERD_SHERD_EXE;
  auto r = sherd::testing::RunCommand(exe + " fracture builtin:sherd --pieces 3 --seed 4 --voxel 0.8 --out " + (dir / "set").string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = sherd::testing::RunCommand(exe + " splice " + (dir / "set").string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("fragments placed"), std::string::npos) << r.output;
  r = sherd::testing::RunCommand(exe + " evaluate " + (dir / "out" / "assembly.json").string() + " --truth " +
                                 (dir / "set" / "truth.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("part accuracy"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("splicing error"), std::string::npos) << r.output;

  // A corrupt fragment among good ones: refused, naming it.
  fs::copy(dir / "set", dir / "bad", fs::copy_options::recursive);
  WriteFileAtomically(dir / "bad" / "fragment_01.ply", "ply\nformat ascii 1.0\nelement vertex 500\nproperty float x\nend_header\n1\n2\n");
  r = sherd::testing::RunCommand(exe + " splice " + (dir / "bad").string() + " --out " + (dir / "bad_out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("fragment_01.ply"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "bad_out" / "assembly.json"));
  // One fragment is no puzzle.
  r = sherd::testing::RunCommand(exe + " splice " + (dir / "set" / "fragment_00.ply").string() + " --out " + (dir / "x").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("two or more"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sherd
