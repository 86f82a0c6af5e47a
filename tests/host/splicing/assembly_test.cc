// SPDX-License-Identifier: GPL-3.0-or-later
// The assembly's steps one at a time, on the amphora's four pieces lying where they belong
// (so every true b_from_a is the identity), with matches made by hand.
#include "host/splicing/assembly.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/base/error.h"
#include "tests/host/splicing/amphora_pieces.h"

namespace sherd {
namespace {

class AssemblerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::vector<Fragment> pieces = sherd::testing::AmphoraInFourPieces();
    // In place: the features' indices refer to the fragments' points.
    fragments_ = new std::vector<AnalysedFragment>(pieces.size());
    features_ = new std::vector<FragmentFeatures>();
    for (std::size_t p = 0; p < pieces.size(); ++p) {
      AnalysedFragment& f = (*fragments_)[p];
      f.name = "piece_" + std::to_string(p);
      f.mesh = pieces[p].mesh;
      f.input = f.mesh.ToPointCloud();
      AnalyseFragment(&f);
      features_->push_back(DescribeFragment(f, {}));
    }
  }
  static void TearDownTestSuite() { delete fragments_, delete features_; }

  // Whether two pieces share a break (at their true poses).
  static bool Meet(int p, int q) { return At(p, q, Rigid3d::Identity()).contact_mm2 > 200; }
  static PairMatch Match(int a, int b, const Rigid3d& b_from_a, double score) {
    PairMatch m;
    m.a = a, m.b = b, m.b_from_a = b_from_a, m.score = score, m.credible = true;
    return m;
  }
  static Contact At(int a, int b, const Rigid3d& b_from_a) {
    const auto& f = *fragments_;
    const auto& d = *features_;
    const double tol = MatchOptions{}.contact * f[std::size_t(a)].spacing_mm;
    return MeasureContact(f[std::size_t(a)], d[std::size_t(a)], f[std::size_t(b)], d[std::size_t(b)], b_from_a, tol, 4);
  }
  // A wrong pose of a in b's frame that runs a's wall through b's: a turned about the
  // amphora's axis (z) and pushed half the 5 mm wall inwards, at the turn that buries the
  // most of it in b.
  static Rigid3d IntoB(int a, int b) {
    Rigid3d best = Rigid3d::Identity();
    double most = -1;
    const Eigen::Vector3d ca = Centroid((*fragments_)[std::size_t(a)].sample.positions);
    for (int deg = 10; deg < 360; deg += 10) {
      Rigid3d t = Rigid3d::Identity();
      t.linear() = Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Vector3d c = t * ca;
      t.translation() = -2.5 * Eigen::Vector3d(c.x(), c.y(), 0).normalized();
      const double pen = At(a, b, t).penetration_mm2;
      if (pen > most) most = pen, best = t;
    }
    return best;
  }
  static std::vector<std::pair<int, int>> MeetingPairs() {
    std::vector<std::pair<int, int>> pairs;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q)
        if (Meet(p, q)) pairs.emplace_back(p, q);
    return pairs;
  }

  static std::vector<AnalysedFragment>* fragments_;
  static std::vector<FragmentFeatures>* features_;
};
std::vector<AnalysedFragment>* AssemblerTest::fragments_ = nullptr;
std::vector<FragmentFeatures>* AssemblerTest::features_ = nullptr;

// The tree takes the best match first unless it pushes one piece into another; matches
// inside a group check the loop instead of joining.
TEST_F(AssemblerTest, TheTreeRefusesCollisionsAndChecksLoops) {
  const auto pairs = MeetingPairs();
  ASSERT_GE(pairs.size(), 4u) << "the four pieces need a loop";
  std::vector<PairMatch> matches;
  const auto [p0, q0] = pairs[0];
  const Rigid3d wrong = IntoB(p0, q0);
  const Contact clash = At(p0, q0, wrong);
  const double smaller = std::min((*fragments_)[std::size_t(p0)].area_mm2, (*fragments_)[std::size_t(q0)].area_mm2);
  ASSERT_GT(clash.penetration_mm2, AssemblyOptions{}.collision_share * smaller + 0.15 * clash.contact_mm2)
      << "the wrong pose must run one wall through the other";
  matches.push_back(Match(p0, q0, wrong, 500));  // the best score, and wrong: a collision
  for (const auto& [p, q] : pairs) matches.push_back(Match(p, q, Rigid3d::Identity(), 100));
  const auto [p1, q1] = pairs[1];
  Rigid3d turned = Rigid3d::Identity();
  turned.linear() = Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  matches.push_back(Match(p1, q1, turned, 50));  // the worst, once all are one group: off the loop
  PairMatch not_credible = Match(p0, q0, Rigid3d::Identity(), 1000);
  not_credible.credible = false;
  matches.push_back(not_credible);

  Assembler a(*fragments_, *features_, matches, {}, {});
  a.GrowTree();
  const auto& use = a.result().edge_use;
  EXPECT_EQ(use[0], EdgeUse::kCollision);
  EXPECT_EQ(use.back(), EdgeUse::kNotCredible);
  EXPECT_EQ(use[matches.size() - 2], EdgeUse::kInconsistent);
  int tree = 0, loop = 0;
  for (std::size_t e = 1; e + 2 < matches.size(); ++e) {
    tree += use[e] == EdgeUse::kTree, loop += use[e] == EdgeUse::kLoop;
    EXPECT_TRUE(use[e] == EdgeUse::kTree || use[e] == EdgeUse::kLoop) << "match " << e << ": " << ToString(use[e]);
  }
  EXPECT_EQ(tree, 3);  // four pieces, one tree
  EXPECT_EQ(loop, int(pairs.size()) - 3);
  for (int p = 1; p < 4; ++p) EXPECT_EQ(a.group()[std::size_t(p)], a.group()[0]);
  EXPECT_FALSE(a.Alone());

  a.Finish();
  const Assembly& as = a.result();
  ASSERT_EQ(as.components, 1);
  EXPECT_EQ(as.refinement.size(), 1u);
  EXPECT_GT(as.contacts, 0);
  const Eigen::Vector3d centre(0, 0, 75);
  for (int p = 1; p < 4; ++p) {
    const Rigid3d error = as.assembly_from_fragment[0].inverse() * as.assembly_from_fragment[std::size_t(p)];
    EXPECT_LT(RotationAngle(error) * 180 / M_PI, 0.1) << "piece " << p;
    EXPECT_LT((error * centre - centre).norm(), 0.1) << "piece " << p;
  }
}

// With no match at all, nothing is placed: every piece alone, no component.
TEST_F(AssemblerTest, NoMatchesPlaceNothing) {
  AssemblyOptions o;
  o.fill_gaps = false, o.join_groups = false;
  const std::vector<PairMatch> none;  // the assembler keeps a reference
  Assembler a(*fragments_, *features_, none, o, {});
  a.GrowTree();
  EXPECT_TRUE(a.Alone());
  a.Finish();
  EXPECT_EQ(a.result().components, 0);
  for (int c : a.result().component) EXPECT_EQ(c, -1);
}

// The steps run one by one end where Run() ends.
TEST_F(AssemblerTest, TheStepsComposeToRun) {
  std::vector<PairMatch> matches;
  for (const auto& [p, q] : MeetingPairs()) matches.push_back(Match(p, q, Rigid3d::Identity(), 100));
  const Assembly whole = Assemble(*fragments_, *features_, matches, {}, {});
  Assembler a(*fragments_, *features_, matches, {}, {});
  a.GrowTree();
  a.SecondChance();
  a.JoinGroups();
  a.Finish();
  ASSERT_EQ(a.result().components, whole.components);
  for (std::size_t p = 0; p < 4; ++p)
    EXPECT_TRUE(a.result().assembly_from_fragment[p].isApprox(whole.assembly_from_fragment[p], 1e-12)) << p;
}

TEST_F(AssemblerTest, BadArgumentsAreRefused) {
  const std::vector<FragmentFeatures> no_features;
  const std::vector<PairMatch> none;
  EXPECT_THROW(Assembler(*fragments_, no_features, none, {}, {}), InputError);
  AssemblyOptions o;
  o.collision_share = -1;
  EXPECT_THROW(Assembler(*fragments_, *features_, none, o, {}), InputError);
}

}  // namespace
}  // namespace sherd
