// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splice_match.h"

#include <gtest/gtest.h>

#include <numeric>

#include "mesh_checks.h"

namespace sherd {
namespace {

// Two halves of a slab 40 x 30 x 8 mm broken across at x = 20, each in its own frame
// (both from the origin), the break faces labelled fracture by hand. `seen` says which of
// B's points the scan got.
struct Halves {
  AnalysedFragment a, b;
  FragmentFeatures fa, fb;
  Rigid3d b_from_a = Rigid3d(Eigen::Translation3d(-20, 0, 0));
};

void Analyse(AnalysedFragment* f, const PointCloud& cloud, bool (*on_break)(const Eigen::Vector3f&)) {
  f->input = cloud;
  AnalyseFragment(f);
  for (std::size_t i = 0; i < f->sample.size(); ++i) f->fracture[i] = on_break(f->sample.positions[i]);
}

void MakeHalves(Halves* h, bool (*seen_of_b)(const Eigen::Vector3f&)) {
  const PointCloud half = SampleSurface(sherd::testing::Box(20, 30, 8), 0.5);
  PointCloud b;
  for (std::size_t i = 0; i < half.size(); ++i)
    if (seen_of_b(half.positions[i])) b.positions.push_back(half.positions[i]), b.normals.push_back(half.normals[i]);
  h->a.name = "half_a";
  h->b.name = "half_b";
  Analyse(&h->a, half, [](const Eigen::Vector3f& p) { return p.x() > 19.5f; });
  Analyse(&h->b, b, [](const Eigen::Vector3f& p) { return p.x() < 0.5f; });
  const MatchOptions o;
  h->fa = DescribeFragment(h->a, o);
  h->fb = DescribeFragment(h->b, o);
}

TEST(MeasureContact, AHoleInOneScanIsNoPenetration) {
  const double tolerance = MatchOptions().contact;
  Halves whole;
  MakeHalves(&whole, [](const Eigen::Vector3f&) { return true; });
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

}  // namespace
}  // namespace sherd
