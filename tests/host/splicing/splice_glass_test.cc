// SPDX-License-Identifier: GPL-3.0-or-later
// Thin shards (paper 001): a glass bowl broken in seven, one shard missing and one of
// another glass among them, spliced by the default path (contours and surfaces) and by the
// contours alone with a match rejected. (The paper's own path is measured by
// bench/splice_bench --glass; its parts are unit-tested in contour_test.)
// One set, made once, for every case.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "common/base/error.h"
#include "common/base/json_util.h"
#include "tests/cli_util.h"
#include "tests/host/splicing/splice_util.h"

namespace sherd {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const sherd::testing::Case kBowl{"builtin:glassbowl", 7, 2, 1, 1};

class SpliceGlass : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(sherd::testing::ScratchDir("sherd_splice_glass"));
    auto_ = new json(sherd::testing::SpliceAndEvaluate(kBowl, *dir_));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete auto_;
  }
  static json Again(const SpliceOptions& o, const std::string& out) {
    const SpliceResult r = Splice(ExpandFragmentPaths({(*dir_ / "set").string()}), o);
    WriteSplice(r, *dir_ / out, o);
    return EvaluateAssembly(*dir_ / out / "assembly.json", *dir_ / "set" / "truth.json").ToJson();
  }
  static fs::path* dir_;
  static json* auto_;
};
fs::path* SpliceGlass::dir_ = nullptr;
json* SpliceGlass::auto_ = nullptr;

TEST_F(SpliceGlass, TheDefaultPathPlacesEveryShardAndLeavesOutTheStray) {
  sherd::testing::ExpectSolved(*auto_, 6, 0.5);
  EXPECT_EQ((*auto_)["intruders_excluded"], 1);
  const json a = ReadJsonFile(*dir_ / "out" / "assembly.json");
  EXPECT_EQ(a["kind"], "auto");
  EXPECT_TRUE(a["contours_used"].get<bool>());
  const json truth = ReadJsonFile(*dir_ / "set" / "truth.json");
  std::set<std::string> strays;
  for (const auto& x : truth["intruders"]) strays.insert(x["name"].get<std::string>());
  for (const auto& f : a["fragments"]) {
    EXPECT_TRUE(f["thin_shell"].get<bool>()) << f["name"];
    if (!strays.count(f["name"].get<std::string>())) {
      EXPECT_NEAR(f["shell_thickness"].get<double>(), 3, 0.3) << f["name"];  // the bowl's wall
    }
  }
}

// The contours alone, with the default path's best match rejected as a person would: it is
// never used, and the shards are placed without it (each is held by other breaks too).
TEST_F(SpliceGlass, TheContoursAlonePlaceEveryShardEvenWithAMatchRejected) {
  const json before = ReadJsonFile(*dir_ / "out" / "assembly.json");
  std::string a, b;
  for (const auto& m : before["matches"])
    if (m["use"] == "tree") {
      a = m["a"], b = m["b"];
      break;
    }
  ASSERT_FALSE(a.empty());
  SpliceOptions o;
  o.kind = SpliceKind::kContour;
  o.reject = {{b, a}};  // either order
  const json e = Again(o, "contour");
  sherd::testing::ExpectSolved(e, 6, 0.5);
  EXPECT_EQ(e["intruders_excluded"], 1);
  const json after = ReadJsonFile(*dir_ / "contour" / "assembly.json");
  EXPECT_EQ(after["kind"], "contour");
  int seen = 0;
  for (const auto& m : after["matches"])
    if (m["a"] == a && m["b"] == b) {
      ++seen;
      EXPECT_TRUE(m["rejected"].get<bool>());
      EXPECT_FALSE(m["credible"].get<bool>());
      EXPECT_NE(m["use"], "tree");
    }
  EXPECT_EQ(seen, 1);
  SpliceOptions bad;
  bad.reject = {{a, "no_such_fragment"}};
  EXPECT_THROW(Splice(ExpandFragmentPaths({(*dir_ / "set").string()}), bad), InputError);
}

}  // namespace
}  // namespace sherd
