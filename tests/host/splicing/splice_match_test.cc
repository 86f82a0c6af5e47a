// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/splice_match.h"

#include <gtest/gtest.h>

#include <numeric>

#include "tests/host/meshing/mesh_checks.h"

namespace sherd {
namespace {

// Two halves of a slab 40 x 30 x 8 mm broken across at x = 20, each in its own frame
// (both from the origin), the break faces labelled fracture by hand. `seen_of_a` and
// `seen_of_b` say which points the scans got.
struct Halves {
  AnalysedFragment a, b;
  FragmentFeatures fa, fb;
  Rigid3d b_from_a = Rigid3d(Eigen::Translation3d(-20, 0, 0));
};

void Analyse(AnalysedFragment* f, const PointCloud& cloud, bool (*on_break)(const Eigen::Vector3f&)) {
  f->input = cloud;
  AnalyseFragment(f);
  for (std::size_t i = 0; i < f->sample.size(); ++i) f->fracture[i] = on_break(f->sample.positions[i]);
  f->segmented = true;
}

bool All(const Eigen::Vector3f&) { return true; }

void MakeHalves(Halves* h, bool (*seen_of_b)(const Eigen::Vector3f&), bool (*seen_of_a)(const Eigen::Vector3f&) = All) {
  const PointCloud half = SampleSurface(sherd::testing::Box(20, 30, 8), 0.5);
  PointCloud a, b;
  for (std::size_t i = 0; i < half.size(); ++i) {
    if (seen_of_a(half.positions[i])) a.positions.push_back(half.positions[i]), a.normals.push_back(half.normals[i]);
    if (seen_of_b(half.positions[i])) b.positions.push_back(half.positions[i]), b.normals.push_back(half.normals[i]);
  }
  h->a.name = "half_a";
  h->b.name = "half_b";
  Analyse(&h->a, a, [](const Eigen::Vector3f& p) { return p.x() > 19.5f; });
  Analyse(&h->b, b, [](const Eigen::Vector3f& p) { return p.x() < 0.5f; });
  const MatchOptions o;
  h->fa = DescribeFragment(h->a, o);
  h->fb = DescribeFragment(h->b, o);
}

TEST(MeasureContact, AHoleInOneScanIsNoPenetration) {
  const double tolerance = MatchOptions().contact;
  Halves whole;
  MakeHalves(&whole, All);
  const Contact fit = MeasureContact(whole.a, whole.fa, whole.b, whole.fb, whole.b_from_a, tolerance);
  EXPECT_GT(fit.contact_mm2, 0.8 * 8 * 30);
  EXPECT_LT(fit.penetration_mm2, 5);

  // B's break face was not scanned: A's face then lies between B's walls, which is no
  // collision, though nothing of B's face is there to touch.
  Halves holed;
  MakeHalves(&holed, [](const Eigen::Vector3f& p) { return p.x() > 0.01f; });
  ASSERT_GT(std::accumulate(holed.b.rim.begin(), holed.b.rim.end(), 0L), 40);
  const Contact hole = MeasureContact(holed.a, holed.fa, holed.b, holed.fb, holed.b_from_a, tolerance);
  EXPECT_LT(hole.contact_mm2, 0.2 * fit.contact_mm2);
  EXPECT_LT(hole.penetration_mm2, 0.1 * fit.contact_mm2);
  // Without the rims, the same pose would be taken for A's face pushed into B.
  AnalysedFragment no_rims = holed.b;
  no_rims.rim.clear();
  const Contact blind = MeasureContact(holed.a, holed.fa, no_rims, holed.fb, holed.b_from_a, tolerance);
  EXPECT_GT(blind.penetration_mm2, 0.5 * fit.contact_mm2);

  // B pushed 4 mm into A is a collision, hole or no hole.
  const Rigid3d overlap(Eigen::Translation3d(-16, 0, 0));
  for (const Halves* h : {&whole, &holed}) {
    const Contact c = MeasureContact(h->a, h->fa, h->b, h->fb, overlap, tolerance);
    EXPECT_GT(c.penetration_mm2, 0.5 * fit.contact_mm2);
  }
}

TEST(Credible, AWallTheScanDidNotSeeIsNoWantOfContinuity) {
  const MatchOptions o;
  Halves whole;
  MakeHalves(&whole, All);
  const Contact fit = MeasureContact(whole.a, whole.fa, whole.b, whole.fb, whole.b_from_a, o.contact);
  EXPECT_GT(fit.continuous_mm2, o.min_continuity_share * fit.contact_mm2);
  EXPECT_TRUE(Credible(fit, whole.a, whole.fa, whole.b, whole.fb, o));

  // A lay on its face (z = 0) and B on its back (z = 8), and neither scan saw the slab's
  // ends (y = 0, 30): no wall of one meets a wall of the other across the break.
  Halves laid;
  MakeHalves(
      &laid, [](const Eigen::Vector3f& p) { return p.z() < 7.99f && p.y() > 0.01f && p.y() < 29.99f; },
      [](const Eigen::Vector3f& p) { return p.z() > 0.01f && p.y() > 0.01f && p.y() < 29.99f; });
  const Contact c = MeasureContact(laid.a, laid.fa, laid.b, laid.fb, laid.b_from_a, o.contact);
  EXPECT_GT(c.contact_mm2, 0.8 * fit.contact_mm2);
  EXPECT_LT(c.continuous_mm2, o.min_continuity_share * c.contact_mm2);
  // Each wall runs into the edge of the other's scan, where the wall it carries on into
  // was not seen: the break passes.
  EXPECT_GT(c.unseen_mm2, o.min_continuity_share * c.contact_mm2);
  EXPECT_TRUE(Credible(c, laid.a, laid.fa, laid.b, laid.fb, o));

  // Not where the other's surface has no hole: walls that stop short of each other are a
  // break matched out of place.
  AnalysedFragment a = laid.a, b = laid.b;
  a.rim.clear(), b.rim.clear();
  const Contact blind = MeasureContact(a, laid.fa, b, laid.fb, laid.b_from_a, o.contact);
  EXPECT_EQ(blind.unseen_mm2, 0);
  EXPECT_FALSE(Credible(blind, a, laid.fa, b, laid.fb, o));
}

}  // namespace
}  // namespace sherd
