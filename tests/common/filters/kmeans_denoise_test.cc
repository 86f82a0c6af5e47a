// SPDX-License-Identifier: GPL-3.0-or-later
// The improved k-means outlier removal (paper 000, §3.4) against ground-truth labels.
#include <gtest/gtest.h>

#include <cmath>

#include "common/base/error.h"
#include "common/filters/denoise.h"
#include "tests/common/filters/denoise_scenes.h"

namespace sherd {
namespace {

using testing::Labelled;
using testing::MakeScene;
using testing::PR;
using testing::Score;

long Removed(const std::vector<std::uint8_t>& keep) {
  long r = 0;
  for (auto k : keep) r += !k;
  return r;
}

TEST(KMeansDenoise, RemovesScatteredOutliers) {
  const Labelled s = MakeScene(2000, 0);
  KMeansReport report;
  const PR pr = Score(s, KMeansKeep(s.cloud, {}, &report));
  std::printf("k-means K_r 2.0: precision %.3f recall %.3f; %d layers, %.2f classes each, mean dbw %.3f\n", pr.precision,
              pr.recall, report.layers, report.mean_classes, report.mean_dbw);
  EXPECT_GT(pr.recall, 0.7);
  EXPECT_GT(pr.precision, 0.95);
  EXPECT_EQ(report.layers, int((s.cloud.size() + 1500) / 3000));
  EXPECT_GE(report.mean_classes, 4.0);
  EXPECT_LE(report.mean_classes, 12.0);
  EXPECT_GT(report.mean_dbw, 0.0);
}

// A quarter of the scene (the middle 30 x 30 mm) with its labels: still five layers, and a
// quarter of the time, which counts under an emulator.
Labelled Middle(const Labelled& whole) {
  Labelled out;
  for (std::size_t i = 0; i < whole.cloud.size(); ++i) {
    const auto& p = whole.cloud.positions[i];
    if (std::abs(p.x()) < 15 && std::abs(p.y()) < 15) out.cloud.positions.push_back(p), out.outlier.push_back(whole.outlier[i]);
  }
  return out;
}

// The paper's behaviour: "the smaller the value of K_r, the more subject points are deleted".
TEST(KMeansDenoise, SmallerKrRemovesMore) {
  const Labelled s = Middle(MakeScene(2000, 0));
  long last = -1;
  double last_recall = 2;
  for (double kr : {3.0, 2.5, 2.0, 1.5, 1.2}) {
    KMeansOptions o;
    o.k_r = kr;
    const auto keep = KMeansKeep(s.cloud, o);
    const PR pr = Score(s, keep);
    std::printf("K_r %.1f: removed %ld, precision %.3f recall %.3f\n", kr, Removed(keep), pr.precision, pr.recall);
    EXPECT_GT(Removed(keep), last) << "K_r " << kr;
    EXPECT_LE(last_recall == 2 ? 0.0 : last_recall, pr.recall + 1e-12) << "K_r " << kr;
    last = Removed(keep);
    last_recall = pr.recall;
  }
}

TEST(KMeansDenoise, DeterministicForASeed) {
  const Labelled s = Middle(MakeScene(500, 5));
  ASSERT_GT(s.cloud.size(), 14000u);
  const auto a = KMeansKeep(s.cloud);
  EXPECT_EQ(a, KMeansKeep(s.cloud));
  KMeansOptions o;
  o.seed = 99;
  (void)KMeansKeep(s.cloud, o);  // another seed runs; the default one still repeats
  EXPECT_EQ(a, KMeansKeep(s.cloud));
}

TEST(KMeansDenoise, SmallCloudsAndBadOptions) {
  PointCloud c;
  c.positions = {{0, 0, 0}, {1, 0, 0}, {5, 0, 0}};
  EXPECT_EQ(KMeansKeep(c), std::vector<std::uint8_t>(3, 1));
  EXPECT_TRUE(KMeansKeep(PointCloud{}).empty());
  KMeansOptions bad;
  bad.k_r = 0;
  EXPECT_THROW(KMeansKeep(c, bad), InputError);
  bad = {};
  bad.min_classes = 5;
  bad.max_classes = 3;
  EXPECT_THROW(KMeansKeep(c, bad), InputError);
}

}  // namespace
}  // namespace sherd
