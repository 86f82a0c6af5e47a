// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/synthetic/evaluate.h"

#include <gtest/gtest.h>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/obj.h"
#include "common/sl/calibration.h"
#include "host/registration/session.h"
#include "host/synthetic/fracture.h"
#include "tests/cli_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// An assembly.json that places every fragment of `truth` at its true pose, seen through
// `assembly_from_original`,, and uses every true adjacency.
json PerfectAssembly(const json& truth, const Rigid3d& assembly_from_original) {
  json fragments = json::array(), matches = json::array();
  for (const auto& f : truth["fragments"]) {
    const Rigid3d a = assembly_from_original * TransformFromJson(f["original_from_fragment"], "truth");
    fragments.push_back({{"file", f["file"]}, {"name", f["name"]}, {"placed", true}, {"component", 0},
                         {"assembly_from_fragment", TransformToJson(a)}});
    for (const auto& n : f["neighbours"])
      if (f["name"].get<std::string>() < n.get<std::string>())
        matches.push_back({{"a", f["name"]}, {"b", n}, {"score", 100.0}, {"kind", "ppf"}, {"rms_mm", 0.0}, {"use", "tree"}});
  }
  return {{"format", "sherd-assembly/1"}, {"units", "mm"}, {"fragments", fragments}, {"matches", matches},
          {"excluded", json::array()}};
}

class EvaluateTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = sherd::testing::ScratchDir("sherd_evaluate_test");
    fs::remove_all(dir_);
    FractureOptions o;
    o.pieces = 3;
    o.voxel_mm = 0.8;
    truth_ = new json(WriteFractureSet("builtin:sherd", dir_, o));
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_);
    delete truth_;
  }
  json Evaluate(const json& assembly, const EvaluateOptions& o = {}) {
    WriteFileAtomically(dir_ / "assembly.json", assembly.dump());
    return EvaluateAssembly(dir_ / "assembly.json", dir_ / "truth.json", o).ToJson();
  }
  static fs::path dir_;
  static json* truth_;
};
fs::path EvaluateTest::dir_;
json* EvaluateTest::truth_ = nullptr;

TEST_F(EvaluateTest, ThePerfectAssemblyScoresPerfectlyInAnyFrame) {
  Rigid3d g = Rigid3d::Identity();
  g.linear() = Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, -1, 2).normalized()).toRotationMatrix();
  g.translation() = Eigen::Vector3d(300, -40, 12);
  const json e = Evaluate(PerfectAssembly(*truth_, g));
  EXPECT_EQ(e["placed"], 3);
  EXPECT_LT(e["rotation_rmse_deg"].get<double>(), 1e-3);
  EXPECT_LT(e["translation_rmse_mm"].get<double>(), 1e-3);
  EXPECT_DOUBLE_EQ(e["part_accuracy"].get<double>(), 1.0);
  EXPECT_LT(e["splicing_error_mm"].get<double>(), 1e-3);
  EXPECT_LT(e["shape_chamfer_mm"].get<double>(), 1e-3);
  EXPECT_DOUBLE_EQ(e["adjacency_precision"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(e["adjacency_recall"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(e["retrieval_map"].get<double>(), 1.0);
}

TEST_F(EvaluateTest, OneMisplacedPieceCountsAloneAndAMissingOneAsTheWorst) {
  json a = PerfectAssembly(*truth_, Rigid3d::Identity());
  // Turn the first fragment by 20 degrees about its own middle.
  const fs::path file = dir_ / (*truth_)["fragments"][0]["file"].get<std::string>();
  const PointCloud c = ReadPointCloud(file);
  Eigen::Vector3d mid = Eigen::Vector3d::Zero();
  for (const auto& p : c.positions) mid += p.cast<double>();
  mid /= double(c.size());
  Rigid3d turn = Rigid3d::Identity();
  turn.linear() = Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  turn.translation() = mid - turn.linear() * mid;
  const Rigid3d placed = TransformFromJson(a["fragments"][0]["assembly_from_fragment"], "a") * turn;
  a["fragments"][0]["assembly_from_fragment"] = TransformToJson(placed);
  json e = Evaluate(a);
  EXPECT_NEAR(e["per_fragment"][0]["rotation_error_deg"].get<double>(), 20, 1e-3);
  EXPECT_LT(e["per_fragment"][0]["translation_error_mm"].get<double>(), 1e-3);  // turned about its centroid
  EXPECT_LT(e["per_fragment"][1]["rotation_error_deg"].get<double>(), 1e-3);  // the others stay right
  EXPECT_NEAR(e["part_accuracy"].get<double>(), 2.0 / 3, 1e-9);
  EXPECT_NEAR(e["rotation_rmse_deg"].get<double>(), std::sqrt(400.0 / 3), 1e-3);
  EXPECT_GT(e["splicing_error_mm"].get<double>(), 0.5);

  a = PerfectAssembly(*truth_, Rigid3d::Identity());
  a["fragments"][2]["placed"] = false;
  a["fragments"][2]["component"] = -1;
  e = Evaluate(a);
  EXPECT_EQ(e["placed"], 2);
  EXPECT_EQ(e["true_fragments_excluded"], 1);
  EXPECT_NEAR(e["rotation_rmse_deg"].get<double>(), std::sqrt(180.0 * 180 / 3), 1e-3);
  EXPECT_NEAR(e["part_accuracy"].get<double>(), 2.0 / 3, 1e-9);
  EXPECT_GT(e["shape_chamfer_mm"].get<double>(), 0.5);  // a third of the object is not there
}

TEST_F(EvaluateTest, AdjacencyCountsOnlyTheMatchesUsed) {
  json a = PerfectAssembly(*truth_, Rigid3d::Identity());
  ASSERT_GE(a["matches"].size(), 2u);
  const std::size_t true_pairs = a["matches"].size();
  a["matches"][0]["use"] = "collision";  // found, but not used
  json wrong = a["matches"][1];
  wrong["b"] = "fragment_99";  // a pair that is no adjacency
  a["matches"].push_back(wrong);
  const json e = Evaluate(a);
  EXPECT_NEAR(e["adjacency_recall"].get<double>(), double(true_pairs - 1) / double(true_pairs), 1e-9);
  EXPECT_NEAR(e["adjacency_precision"].get<double>(), double(true_pairs - 1) / double(true_pairs), 1e-9);
}

TEST_F(EvaluateTest, APiecePlacedInAGapCountsTheNeighboursItMeets) {
  json a = PerfectAssembly(*truth_, Rigid3d::Identity());
  ASSERT_GE(a["matches"].size(), 2u);
  const std::size_t true_pairs = a["matches"].size();
  // The first match was not used; its piece went into the gap and meets the other there.
  a["matches"][0]["use"] = "not credible";
  a["gap_fills"] =
      json::array({{{"fragment", a["matches"][0]["a"]}, {"touches", json::array({a["matches"][0]["b"]})}}});
  EXPECT_NEAR(Evaluate(a)["adjacency_recall"].get<double>(), 1.0, 1e-9);
  a["gap_fills"][0]["touches"].push_back("fragment_99");  // no neighbour of it
  const json e = Evaluate(a);
  EXPECT_NEAR(e["adjacency_recall"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(e["adjacency_precision"].get<double>(), double(true_pairs) / double(true_pairs + 1), 1e-9);
}

TEST_F(EvaluateTest, GroupsJoinedAsWholesCountThePairsThatMeet) {
  json a = PerfectAssembly(*truth_, Rigid3d::Identity());
  ASSERT_GE(a["matches"].size(), 2u);
  const std::size_t true_pairs = a["matches"].size();
  // The first match was not used: its pieces met when their groups were joined.
  a["matches"][0]["use"] = "not credible";
  EXPECT_LT(Evaluate(a)["adjacency_recall"].get<double>(), 1.0);
  const json pair = json::array({a["matches"][0]["a"], a["matches"][0]["b"]});
  a["group_joins"] = json::array({{{"moved", json::array({pair[0]})}, {"touches", json::array({pair})}}});
  EXPECT_NEAR(Evaluate(a)["adjacency_recall"].get<double>(), 1.0, 1e-9);
  a["group_joins"][0]["touches"].push_back(json::array({pair[0], "fragment_99"}));  // no neighbour of it
  const json e = Evaluate(a);
  EXPECT_NEAR(e["adjacency_recall"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(e["adjacency_precision"].get<double>(), double(true_pairs) / double(true_pairs + 1), 1e-9);
}

TEST_F(EvaluateTest, BadFilesAreNamed) {
  WriteFileAtomically(dir_ / "bad.json", "{\"format\": \"something-else\"}");
  try {
    EvaluateAssembly(dir_ / "bad.json", dir_ / "truth.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(EvaluateAssembly(dir_ / "missing.json", dir_ / "truth.json"), InputError);
  // A field of the wrong type: named with the file, not a bare JSON error.
  json a = PerfectAssembly(*truth_, Rigid3d::Identity());
  a["group_joins"] = json::array({{{"moved", json::array()}, {"touches", json::array({5})}}});
  WriteFileAtomically(dir_ / "wrong_type.json", a.dump());
  try {
    EvaluateAssembly(dir_ / "wrong_type.json", dir_ / "truth.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("wrong_type.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sherd
