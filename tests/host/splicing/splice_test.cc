// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/splice.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/ply.h"
#include "common/sl/calibration.h"
#include "host/registration/session.h"
#include "host/synthetic/evaluate.h"
#include "host/synthetic/fracture.h"
#include "tests/cli_util.h"
#include "tests/host/splicing/splice_util.h"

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
  // The reassembly guide: every piece glued once, each onto pieces glued before it that are
  // its true neighbours, with a picture per joint.
  const json truth = ReadJsonFile(dir / "set" / "truth.json");
  std::map<std::string, std::set<std::string>> neighbours;
  for (const auto& f : truth["fragments"])
    for (const auto& n : f["neighbours"]) neighbours[f["name"].get<std::string>()].insert(n.get<std::string>());
  ASSERT_EQ(a["gluing"].size(), 1u);
  const json steps = a["gluing"][0]["steps"];
  ASSERT_EQ(steps.size(), 4u);
  std::set<std::string> glued;
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const std::string name = steps[s]["fragment"];
    EXPECT_TRUE(glued.insert(name).second) << name << " glued twice";
    if (s == 0) continue;
    EXPECT_FALSE(steps[s]["onto"].empty()) << name;
    EXPECT_GT(steps[s]["contact_mm2"].get<double>(), 0) << name;
    for (const auto& o : steps[s]["onto"]) {
      EXPECT_TRUE(glued.count(o.get<std::string>())) << name << " onto " << o << ", not yet glued";
      EXPECT_TRUE(neighbours[name].count(o.get<std::string>())) << name << " onto " << o << ": no true neighbour";
    }
  }
  // Prim's order: each step glues the piece holding most onto the glued ones (the contacts of
  // the tree's and loops' matches: this set needs no gap fill or group join).
  ASSERT_TRUE(a["gap_fills"].empty() && a["group_joins"].empty());
  std::map<std::pair<std::string, std::string>, double> contact;
  for (const auto& m : a["matches"])
    if (m["use"] == "tree" || m["use"] == "loop") {
      contact[{m["a"], m["b"]}] += m["contact_mm2"].get<double>();
      contact[{m["b"], m["a"]}] += m["contact_mm2"].get<double>();
    }
  std::set<std::string> before;
  for (std::size_t s = 0; s < steps.size(); ++s) {
    auto hold = [&](const std::string& x) {
      double h = 0;
      for (const auto& g : before) h += contact.count({x, g}) ? contact.at({x, g}) : 0;
      return h;
    };
    const std::string name = steps[s]["fragment"];
    if (s > 0) {
      EXPECT_NEAR(steps[s]["contact_mm2"].get<double>(), hold(name), 1e-6) << name;
      for (const auto& f : a["fragments"]) {
        if (before.count(f["name"]) || f["name"] == name) continue;
        EXPECT_GE(hold(name), hold(f["name"])) << name << " before " << f["name"];
      }
    }
    before.insert(name);
  }
  EXPECT_TRUE(fs::exists(dir / "out" / "report" / "guide0_step4.png"));
  EXPECT_NE(text.find("Reassembly guide"), std::string::npos);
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

  // Nothing else changes: the seven alone are placed as they were among the intruders.
  const json truth = ReadJsonFile(dir / "set" / "truth.json");
  std::set<std::string> intruders;
  for (const auto& x : truth["intruders"]) intruders.insert(x["name"].get<std::string>());
  std::vector<fs::path> files;
  for (const auto& path : ExpandFragmentPaths({(dir / "set").string()}))
    if (!intruders.count(path.stem().string())) files.push_back(path);
  ASSERT_EQ(files.size(), 7u);
  const SpliceResult alone = Splice(files);
  WriteSplice(alone, dir / "alone");
  const json with = ReadJsonFile(dir / "out" / "assembly.json"),
             without = ReadJsonFile(dir / "alone" / "assembly.json");
  std::map<std::string, Rigid3d> pose_with, pose_without;
  for (const auto& f : with["fragments"])
    pose_with[f["name"]] = TransformFromJson(f["assembly_from_fragment"], "assembly_from_fragment");
  for (const auto& f : without["fragments"])
    pose_without[f["name"]] = TransformFromJson(f["assembly_from_fragment"], "assembly_from_fragment");
  const std::string anchor = without["fragments"][0]["name"];
  double worst_deg = 0, worst_mm = 0;
  for (const AnalysedFragment& f : alone.fragments) {
    // Each relative to one piece: the assembly frame is a piece's own, and may be another's.
    const Rigid3d a = pose_with.at(anchor).inverse() * pose_with.at(f.name);
    const Rigid3d b = pose_without.at(anchor).inverse() * pose_without.at(f.name);
    const Rigid3d d = a.inverse() * b;
    const Eigen::Vector3d centre = Centroid(f.sample.positions);
    worst_deg = std::max(worst_deg, RotationAngle(d) * 180 / M_PI);
    worst_mm = std::max(worst_mm, (d * centre - centre).norm());
  }
  std::printf("the seven with and without the intruders: poses differ by %.2g deg, %.2g mm\n", worst_deg, worst_mm);
  EXPECT_LT(worst_deg, 1e-3);
  EXPECT_LT(worst_mm, 1e-3);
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
