// SPDX-License-Identifier: GPL-3.0-or-later
// Outlier removal against ground-truth labels: a scanned-like surface, scattered
// outliers and small outlier clusters.
#include "common/filters/denoise.h"

#include <gtest/gtest.h>

#include <random>

#include "common/base/error.h"
#include "common/io/ply.h"
#include "tests/cli_util.h"
#include "tests/common/filters/denoise_scenes.h"

namespace sherd {
namespace {

using testing::Labelled;
using testing::MakeScene;
using testing::PR;
using testing::Score;

TEST(Denoise, StatisticalRemovesScatteredOutliers) {
  const Labelled s = MakeScene(2000, 0);
  const PR pr = Score(s, StatisticalKeep(s.cloud));
  std::printf("statistical: precision %.3f recall %.3f\n", pr.precision, pr.recall);
  EXPECT_GT(pr.precision, 0.95);
  EXPECT_GT(pr.recall, 0.95);
}

TEST(Denoise, RadiusRemovesScatteredOutliers) {
  const Labelled s = MakeScene(2000, 0);
  RadiusOptions o;
  o.radius_mm = 0.8;
  o.min_neighbors = 6;
  const PR pr = Score(s, RadiusKeep(s.cloud, o));
  std::printf("radius: precision %.3f recall %.3f\n", pr.precision, pr.recall);
  EXPECT_GT(pr.precision, 0.99);
  EXPECT_GT(pr.recall, 0.98);
}

TEST(Denoise, ComponentsRemoveSmallClustersThatDensityFiltersKeep) {
  const Labelled s = MakeScene(0, 40);
  // Dense clusters pass a radius test...
  RadiusOptions ro;
  ro.radius_mm = 0.8;
  EXPECT_LT(Score(s, RadiusKeep(s.cloud, ro)).recall, 0.5);
  // ...but are non-connected items of the surface.
  ComponentOptions co;
  co.radius_mm = 0.8;
  co.min_size = 100;
  const PR pr = Score(s, ComponentKeep(s.cloud, co));
  std::printf("components: precision %.3f recall %.3f\n", pr.precision, pr.recall);
  EXPECT_EQ(pr.precision, 1.0);
  EXPECT_EQ(pr.recall, 1.0);
}

// The cell-swept statistics against every pair: clouds of uneven density, with
// isolated points that take the k-d tree path.
TEST(Denoise, StatisticalMatchesABruteForceSearch) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-10, 10);
  PointCloud c;
  for (int i = 0; i < 1500; ++i) c.positions.emplace_back(u(rng), u(rng), 0.1f * u(rng));        // a dense slab
  for (int i = 0; i < 300; ++i) c.positions.emplace_back(3 * u(rng), 3 * u(rng), 20 + u(rng));  // sparse
  for (int i = 0; i < 30; ++i) c.positions.emplace_back(5 * u(rng), 5 * u(rng), 5 * u(rng));    // scattered
  for (int k : {1, 4, 16}) {
    const std::size_t n = c.size();
    std::vector<float> mean_d(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::vector<float> d2;
      for (std::size_t j = 0; j < n; ++j)
        if (j != i) d2.push_back((c.positions[i] - c.positions[j]).squaredNorm());
      std::sort(d2.begin(), d2.end());
      double s = 0;
      for (int j = 0; j < k; ++j) s += std::sqrt(d2[j]);
      mean_d[i] = float(s / k);
    }
    double sum = 0, sum2 = 0;
    for (float d : mean_d) sum += d, sum2 += double(d) * d;
    const double mu = sum / n, limit = mu + 1.5 * std::sqrt(sum2 / n - mu * mu);
    std::vector<std::uint8_t> expected(n);
    for (std::size_t i = 0; i < n; ++i) expected[i] = mean_d[i] <= limit;
    const auto keep = StatisticalKeep(c, {k, 1.5});
    EXPECT_EQ(keep, expected) << "k " << k;
    long removed = 0;
    for (auto x : keep) removed += !x;
    EXPECT_GT(removed, 0) << "k " << k;
  }
}

// The cell-based components against a breadth-first search over all pairs.
TEST(Denoise, ComponentsMatchABruteForceSearch) {
  std::mt19937 rng(4);
  std::normal_distribution<float> blob(0, 1.0f);
  std::uniform_real_distribution<float> u(-20, 20);
  std::uniform_int_distribution<int> size(1, 80);
  PointCloud c;
  for (int b = 0; b < 40; ++b) {
    const Eigen::Vector3f centre(u(rng), u(rng), u(rng));
    for (int i = size(rng); i > 0; --i) c.positions.push_back(centre + Eigen::Vector3f(blob(rng), blob(rng), blob(rng)));
  }
  for (double radius : {0.5, 1.0, 2.0})
    for (int min_size : {1, 10, 40}) {
      const std::size_t n = c.size();
      std::vector<int> label(n, -1);
      std::vector<int> members;
      int labels = 0;
      for (std::size_t s0 = 0; s0 < n; ++s0) {
        if (label[s0] >= 0) continue;
        std::vector<std::size_t> stack = {s0};
        label[s0] = labels;
        while (!stack.empty()) {
          const std::size_t i = stack.back();
          stack.pop_back();
          for (std::size_t j = 0; j < n; ++j)
            if (label[j] < 0 && (c.positions[i] - c.positions[j]).norm() <= radius) {
              label[j] = labels;
              stack.push_back(j);
            }
        }
        ++labels;
      }
      std::vector<int> count(labels, 0);
      for (int l : label) ++count[l];
      std::vector<std::uint8_t> expected(n);
      for (std::size_t i = 0; i < n; ++i) expected[i] = count[label[i]] >= min_size;
      EXPECT_EQ(ComponentKeep(c, {radius, min_size}), expected) << "radius " << radius << " min size " << min_size;
    }
}

TEST(Denoise, SelectKeepsAttributesAndChecksTheMask) {
  PointCloud c;
  c.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  c.quality = {0.1f, 0.2f, 0.3f};
  const PointCloud k = Select(c, {1, 0, 1});
  ASSERT_EQ(k.size(), 2u);
  EXPECT_EQ(k.quality[1], 0.3f);
  EXPECT_THROW(Select(c, {1, 0}), InputError);
  StatisticalOptions bad;
  bad.k = 0;
  EXPECT_THROW(StatisticalKeep(c, bad), InputError);
}

// Over many blocks (the selection is parallel by blocks), every attribute in order.
TEST(Denoise, SelectOfALargeCloudKeepsTheOrder) {
  std::mt19937 rng(5);
  PointCloud c;
  std::vector<std::uint8_t> keep;
  for (int i = 0; i < 100000; ++i) {
    c.positions.emplace_back(float(i), 0, 0);
    c.normals.emplace_back(0, 0, 1);
    c.colors.push_back({std::uint8_t(i), std::uint8_t(i >> 8), 0});
    c.quality.push_back(float(i));
    keep.push_back(std::uint8_t(rng() % 3 == 0));
  }
  keep[0] = keep[99999] = 1;
  const PointCloud k = Select(c, keep);
  std::size_t o = 0;
  for (int i = 0; i < 100000; ++i) {
    if (!keep[i]) continue;
    ASSERT_LT(o, k.size());
    EXPECT_EQ(k.positions[o].x(), float(i));
    EXPECT_EQ(k.quality[o], float(i));
    EXPECT_EQ(k.colors[o][0], std::uint8_t(i));
    ++o;
  }
  EXPECT_EQ(o, k.size());
  EXPECT_EQ(k.normals.size(), k.size());
}

#ifdef SHERD_SHERD_EXE  // the host tool's command (not in a device-only build)
TEST(Denoise, CommandLine) {
  const auto dir = sherd::testing::ScratchDir("sherd_denoise_test");
  std::filesystem::create_directories(dir);
  const Labelled s = MakeScene(500, 5);
  WritePly(dir / "in.ply", s.cloud);
  const auto r = sherd::testing::RunCommand(std::string(SHERD_SHERD_EXE) + " denoise " + (dir / "in.ply").string() +
                                            " --method components --radius 0.8 --out " + (dir / "out.ply").string());
  EXPECT_EQ(r.status, 0) << r.output;
  const PlyData d = ReadPly(dir / "out.ply");
  EXPECT_LT(d.cloud.size(), s.cloud.size());
  EXPECT_GE(d.cloud.size(), s.cloud.size() - 500 - 60);
  const auto k = sherd::testing::RunCommand(std::string(SHERD_SHERD_EXE) + " denoise " + (dir / "in.ply").string() +
                                            " --method kmeans --kr 2.0 --out " + (dir / "k.ply").string());
  EXPECT_EQ(k.status, 0) << k.output;
  EXPECT_LT(ReadPly(dir / "k.ply").cloud.size(), s.cloud.size());
  EXPECT_EQ(sherd::testing::RunCommand(std::string(SHERD_SHERD_EXE) + " denoise " + (dir / "in.ply").string() +
                                       " --method median --out " + (dir / "x.ply").string())
                .status,
            2);
  EXPECT_EQ(sherd::testing::RunCommand(std::string(SHERD_SHERD_EXE) + " denoise " + (dir / "in.ply").string() +
                                       " --method kmeans --kr -1 --out " + (dir / "x.ply").string())
                .status,
            2);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.ply"));
  std::filesystem::remove_all(dir);
}
#endif

}  // namespace
}  // namespace sherd
