// SPDX-License-Identifier: GPL-3.0-or-later
// Outlier removal against ground-truth labels: a scanned-like surface, scattered
// outliers and small outlier clusters.
#include "common/denoise.h"

#include <gtest/gtest.h>

#include <random>

#include "../cli_util.h"
#include "common/error.h"
#include "common/ply.h"

namespace sherd {
namespace {

struct Labelled {
  PointCloud cloud;
  std::vector<std::uint8_t> outlier;
};

// A gently curved 60 x 60 mm surface sampled every 0.25 mm with 0.02 mm noise, plus
// scattered points 3 to 13 mm off it and clusters of 12 points floating above it.
Labelled MakeScene(int scattered, int clusters) {
  Labelled s;
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0, 0.02f);
  std::uniform_real_distribution<float> u(-30, 30), h(-10, 10);
  for (float x = -30; x < 30; x += 0.25f)
    for (float y = -30; y < 30; y += 0.25f) {
      s.cloud.positions.emplace_back(x, y, 0.002f * (x * x + y * y) / 2 + noise(rng));
      s.outlier.push_back(0);
    }
  for (int i = 0; i < scattered; ++i) {  // at least 3 mm off the surface
    const float x = u(rng), y = u(rng), off = h(rng);
    s.cloud.positions.emplace_back(x, y, 0.002f * (x * x + y * y) / 2 + off + (off > 0 ? 3 : -3));
    s.outlier.push_back(1);
  }
  std::normal_distribution<float> spread(0, 0.15f);
  for (int c = 0; c < clusters; ++c) {
    const Eigen::Vector3f centre(u(rng), u(rng), 5 + std::abs(h(rng)));
    for (int i = 0; i < 12; ++i) {
      s.cloud.positions.push_back(centre + Eigen::Vector3f(spread(rng), spread(rng), spread(rng)));
      s.outlier.push_back(1);
    }
  }
  return s;
}

struct PR {
  double precision, recall;  // of the removed points being outliers
};

PR Score(const Labelled& s, const std::vector<std::uint8_t>& keep) {
  long tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    const bool removed = !keep[i];
    tp += removed && s.outlier[i];
    fp += removed && !s.outlier[i];
    fn += !removed && s.outlier[i];
  }
  return {tp + fp ? double(tp) / (tp + fp) : 1.0, tp + fn ? double(tp) / (tp + fn) : 1.0};
}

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
  EXPECT_EQ(sherd::testing::RunCommand(std::string(SHERD_SHERD_EXE) + " denoise " + (dir / "in.ply").string() +
                                       " --method kmeans --out " + (dir / "x.ply").string())
                .status,
            2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sherd
