// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/open_breaks.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>

#include "common/base/error.h"
#include "common/sim/builtin_objects.h"
#include "common/sim/mesh_distance.h"
#include "host/splicing/assembly.h"
#include "host/synthetic/fracture.h"
#include "tests/host/registration/perturbation.h"
#include "tests/host/splicing/amphora_pieces.h"

namespace sherd {
namespace {

// The amphora in four pieces, in the original's frame, analysed once for all the tests.
class OpenBreaksTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pieces_ = new std::vector<Fragment>(sherd::testing::AmphoraInFourPieces());
    // In place: the features' indices refer to the fragments' points.
    fragments_ = new std::vector<AnalysedFragment>(pieces_->size());
    features_ = new std::vector<FragmentFeatures>();
    for (std::size_t p = 0; p < pieces_->size(); ++p) {
      AnalysedFragment& f = (*fragments_)[p];
      f.name = "piece_" + std::to_string(p);
      f.mesh = (*pieces_)[p].mesh;
      f.input = f.mesh.ToPointCloud();
      AnalyseFragment(&f);
      features_->push_back(DescribeFragment(f, {}));
    }
  }
  static void TearDownTestSuite() { delete pieces_, delete fragments_, delete features_; }

  // Fracture points of `self` within `r` of `other`'s fracture, both in the original frame.
  static std::vector<std::uint8_t> OnBreakWith(int self, int other, double r) {
    const auto& a = (*fragments_)[std::size_t(self)];
    const auto& b = (*fragments_)[std::size_t(other)];
    std::vector<std::uint8_t> out(a.sample.size(), 0);
    for (std::size_t i = 0; i < a.sample.size(); ++i) {
      std::uint32_t j = 0;
      float d2 = 0;
      out[i] =
          a.fracture[i] &&
          (*features_)[std::size_t(other)].sample_index->NearestWithin(a.sample.positions[i], float(r * r), &j, &d2) &&
          b.fracture[j];
    }
    return out;
  }

  static std::vector<Fragment>* pieces_;
  static std::vector<AnalysedFragment>* fragments_;
  static std::vector<FragmentFeatures>* features_;
};
std::vector<Fragment>* OpenBreaksTest::pieces_ = nullptr;
std::vector<AnalysedFragment>* OpenBreaksTest::fragments_ = nullptr;
std::vector<FragmentFeatures>* OpenBreaksTest::features_ = nullptr;

long Count(const std::vector<std::uint8_t>& v) { return long(std::count(v.begin(), v.end(), 1)); }

TEST_F(OpenBreaksTest, ClosedBreaksGoAndTheBreaksWithAnAbsentPieceStay) {
  const auto& f = *fragments_;
  const int absent = 3;
  // Which pieces meet the absent one: the group keeps those breaks open.
  std::vector<int> members;
  long intact = 0, facing_absent = 0, closed = 0;
  for (int p = 0; p < 4; ++p) {
    if (p == absent) continue;
    members.push_back(p);
    intact += long(f[std::size_t(p)].sample.size()) - Count(f[std::size_t(p)].fracture);
    facing_absent += Count(OnBreakWith(p, absent, 1.0));
    for (int q = 0; q < 4; ++q)
      if (q != p && q != absent) closed += Count(OnBreakWith(p, q, 1.0));
  }
  ASSERT_GT(facing_absent, 500);
  ASSERT_GT(closed, 500);
  const std::vector<Rigid3d> poses(4, Rigid3d::Identity());
  const double s = f[0].spacing_mm;
  const AnalysedFragment open = OpenBreaks(f, *features_, poses, members, 1.5 * s);
  ASSERT_EQ(open.fracture.size(), open.sample.size());
  ASSERT_EQ(open.k1.size(), open.sample.size());
  EXPECT_EQ(long(open.sample.size()) - Count(open.fracture), intact);  // the walls are all kept

  // No kept fracture point lies on another member's break; nearly all that face the
  // absent piece are kept.
  long on_closed = 0, kept_facing = 0;
  const KnnIndex absent_index(f[absent].sample.positions);
  for (std::size_t i = 0; i < open.sample.size(); ++i) {
    if (!open.fracture[i]) continue;
    const Eigen::Vector3f& q = open.sample.positions[i];
    std::uint32_t j = 0;
    float d2 = 0;
    // The member it came from holds it exactly; the others' breaks must be beyond reach.
    for (int p : members) {
      const KnnIndex& index = *(*features_)[std::size_t(p)].sample_index;
      const bool own = index.NearestWithin(q, 1e-8f, &j, &d2);
      on_closed += !own && index.NearestWithin(q, float(2.25 * s * s), &j, &d2) && f[std::size_t(p)].fracture[j];
    }
    kept_facing += absent_index.NearestWithin(q, float(s * s), &j, &d2) && f[absent].fracture[j];
  }
  EXPECT_EQ(on_closed, 0);
  EXPECT_GT(double(kept_facing), 0.9 * double(facing_absent));
  EXPECT_LT(open.fracture_area_mm2, double(Count(f[0].fracture) + Count(f[1].fracture) + Count(f[2].fracture)) * s * s -
                                        0.5 * double(closed) * s * s);

  // What matching needs: keys, break edges and dense points on the open breaks.
  const FragmentFeatures of = DescribeFragment(open, {});
  EXPECT_GT(of.keys.size(), 100u);
  EXPECT_GT(of.edges.size(), 50u);
  EXPECT_GT(of.dense().size(), of.fracture().size());
}

TEST_F(OpenBreaksTest, AllPiecesTogetherLeaveLittleOpenAndTheFrameIsTheGroups) {
  const auto& f = *fragments_;
  const double s = f[0].spacing_mm;
  long fracture = 0;
  for (const auto& x : f) fracture += Count(x.fracture);
  const Rigid3d group_from_original(Eigen::Translation3d(40, -25, 110) *
                                    Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, -0.5).normalized()));
  const std::vector<Rigid3d> identity(4, Rigid3d::Identity()), moved(4, group_from_original);
  const AnalysedFragment a = OpenBreaks(f, *features_, identity, {0, 1, 2, 3}, 1.5 * s);
  const AnalysedFragment b = OpenBreaks(f, *features_, moved, {0, 1, 2, 3}, 1.5 * s);
  // The whole vessel: every real break is closed. What stays open is what the
  // segmentation took for break on the vessel's own surface (the foot ring's creases).
  const MeshDistance original(MakeAmphora());
  PointCloud open_fracture;
  for (std::size_t i = 0; i < a.sample.size(); ++i)
    if (a.fracture[i]) open_fracture.positions.push_back(a.sample.positions[i]);
  long on_a_break = 0;
  for (double d : original.Distances(open_fracture.positions)) on_a_break += d > 0.3;
  std::printf("open fracture %zu of %ld points, %ld of them off the vessel's surface\n", open_fracture.size(), fracture,
              on_a_break);
  EXPECT_LT(double(on_a_break), 0.02 * double(fracture));
  ASSERT_EQ(a.sample.size(), b.sample.size());
  double worst = 0, worst_normal = 0;
  for (std::size_t i = 0; i < a.sample.size(); ++i) {
    worst = std::max(
        worst,
        (group_from_original * a.sample.positions[i].cast<double>() - b.sample.positions[i].cast<double>()).norm());
    worst_normal = std::max(worst_normal, (group_from_original.linear() * a.sample.normals[i].cast<double>() -
                                           b.sample.normals[i].cast<double>())
                                              .norm());
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_LT(worst_normal, 1e-5);
}

// A piece that no pairwise match placed is matched against a group's open breaks, and its
// residual there reads every member it meets at once: at the tree's poses, which carry
// each match's error, a true fit can fail the residual test. The group's poses must agree
// first. Here each match is 0.5 degrees and 0.3 mm off. On this coarse fixture the lone
// piece's break closes to 0.081 mm at the true poses and 0.093 mm at the tree's; the limit
// is set between them (0.088 mm), where a noisier scan's residuals sit against the default
// (the amphora scanned in ten pieces: 0.089 mm refined, 0.114 mm at the tree's poses,
// against 0.104 mm).
TEST_F(OpenBreaksTest, APieceLeftAloneIsPlacedOnceTheGroupsPosesAgree) {
  const auto& f = *fragments_;
  const int alone = 3;
  std::mt19937 rng(5);
  std::vector<PairMatch> matches;
  int joins = 0;
  for (int p = 0; p < 4; ++p)
    for (int q = p + 1; q < 4; ++q) {
      PairMatch m;
      m.a = p, m.b = q;
      // The pieces lie in the original's frame, so the true b_from_a is the identity.
      m.b_from_a = sherd::testing::Perturbation(rng, 0.5, 0.3);
      m.credible = p != alone && q != alone && Count(OnBreakWith(p, q, 1.0)) > 200;
      m.score = m.credible ? 100 : 0;
      joins += m.credible;
      matches.push_back(m);
    }
  ASSERT_GE(joins, 2);  // the other three make one group
  MatchOptions match;
  match.max_rms_share = 0.51;
  const Assembly as = Assemble(f, *features_, matches, {}, match);
  ASSERT_EQ(as.components, 1);
  for (int p = 0; p < 4; ++p) EXPECT_EQ(as.component[std::size_t(p)], 0) << "piece " << p;
  ASSERT_EQ(as.gap_fills.size(), 1u);
  EXPECT_EQ(as.gap_fills[0].fragment, alone);
  std::printf("the lone piece against the group's open breaks: residual %.4f mm\n", as.gap_fills[0].contact.rms_mm);
  const Eigen::Vector3d centre(0, 0, 75);
  for (int p = 1; p < 4; ++p) {
    const Rigid3d error = as.assembly_from_fragment[0].inverse() * as.assembly_from_fragment[std::size_t(p)];
    EXPECT_LT(RotationAngle(error) * 180 / M_PI, 0.1) << "piece " << p;
    EXPECT_LT((error * centre - centre).norm(), 0.1) << "piece " << p;
  }
}

// Two groups that no pairwise match joins -- every match between them left out, as
// when each break between them is too small or too little seen to be believed alone --
// are matched as wholes, one's open breaks against the other's, and joined.
TEST_F(OpenBreaksTest, TwoGroupsThatNoMatchJoinsAreJoinedAsWholes) {
  const auto& f = *fragments_;
  auto meet = [&](int p, int q) { return Count(OnBreakWith(p, q, 1.0)) > 200; };
  // Two pairs of neighbours that also meet each other.
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [p, q, x, y] : std::vector<std::array<int, 4>>{{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2}})
    if (meet(p, q) && meet(x, y) && (meet(p, x) || meet(p, y) || meet(q, x) || meet(q, y))) pairs = {{p, q}, {x, y}};
  ASSERT_EQ(pairs.size(), 2u);
  std::vector<PairMatch> matches;
  for (int p = 0; p < 4; ++p)
    for (int q = p + 1; q < 4; ++q) {
      PairMatch m;
      m.a = p, m.b = q;
      m.b_from_a = Rigid3d::Identity();  // the pieces lie in the original's frame
      m.credible = std::find(pairs.begin(), pairs.end(), std::make_pair(p, q)) != pairs.end();
      m.score = m.credible ? 100 : 0;
      matches.push_back(m);
    }
  AssemblyOptions apart;
  apart.join_groups = false;
  EXPECT_EQ(Assemble(f, *features_, matches, apart, {}).components, 2);

  const Assembly as = Assemble(f, *features_, matches, {}, {});
  ASSERT_EQ(as.components, 1);
  ASSERT_EQ(as.group_joins.size(), 1u);
  EXPECT_EQ(as.group_joins[0].moved.size(), 2u);
  ASSERT_FALSE(as.group_joins[0].touches.empty());
  for (const auto& [x, k] : as.group_joins[0].touches) EXPECT_TRUE(meet(x, k)) << x << " does not meet " << k;
  std::printf("the groups against each other: contact %.0f mm2, residual %.4f mm, %zu pieces meet\n",
              as.group_joins[0].contact.contact_mm2, as.group_joins[0].contact.rms_mm,
              as.group_joins[0].touches.size());
  const Eigen::Vector3d centre(0, 0, 75);
  for (int p = 1; p < 4; ++p) {
    const Rigid3d error = as.assembly_from_fragment[0].inverse() * as.assembly_from_fragment[std::size_t(p)];
    EXPECT_LT(RotationAngle(error) * 180 / M_PI, 0.1) << "piece " << p;
    EXPECT_LT((error * centre - centre).norm(), 0.1) << "piece " << p;
  }
}

TEST_F(OpenBreaksTest, BadArgumentsAreRefused) {
  const std::vector<Rigid3d> poses(4, Rigid3d::Identity());
  EXPECT_THROW(OpenBreaks(*fragments_, *features_, poses, {}, 1.5), InputError);
  EXPECT_THROW(OpenBreaks(*fragments_, *features_, {Rigid3d::Identity()}, {0, 1}, 1.5), InputError);
  EXPECT_THROW(OpenBreaks(*fragments_, *features_, poses, {0, 4}, 1.5), InputError);
}

}  // namespace
}  // namespace sherd
