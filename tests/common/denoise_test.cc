// SPDX-License-Identifier: GPL-3.0-or-later
// Outlier removal against ground-truth labels: a scanned-like surface, scattered
// outliers and small outlier clusters.
#include "common/denoise.h"

#include <gtest/gtest.h>

#include "../cli_util.h"
#include "denoise_scenes.h"
#include "common/error.h"
#include "common/ply.h"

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

}  // namespace
}  // namespace sherd
