// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/fusion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/base/error.h"

namespace sherd {
namespace {

// A 40 x 40 mm patch of the plane z = offset, 0.2 mm spacing, noise sigma along z.
PointCloud NoisyPlane(double offset, double sigma, float normal_z, std::mt19937& rng, float quality = 1) {
  std::normal_distribution<double> g(0, sigma);
  PointCloud c;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j) {
      c.positions.emplace_back(0.2f * float(i), 0.2f * float(j), float(offset + g(rng)));
      c.normals.emplace_back(0, 0, normal_z);
      c.quality.push_back(quality);
    }
  return c;
}

double RmsZ(const PointCloud& c, double offset) {
  double s = 0;
  for (const auto& p : c.positions) s += (p.z() - offset) * (p.z() - offset);
  return std::sqrt(s / double(c.size()));
}

TEST(Fusion, OverlappingViewsAverageTheNoiseDown) {
  std::mt19937 rng(1);
  const PointCloud a = NoisyPlane(10, 0.05, 1, rng), b = NoisyPlane(10, 0.05, 1, rng);
  FusionReport r;
  const PointCloud one = FuseViews({a}), two = FuseViews({a, b}, {}, &r);
  EXPECT_EQ(r.input_points, 80000);
  EXPECT_EQ(r.output_points, long(two.size()));
  // 0.5 mm cells hold ~6 points of one view: the mean of n points has sigma / sqrt(n).
  EXPECT_LT(RmsZ(one, 10), 0.05 / 2);
  EXPECT_LT(RmsZ(two, 10), RmsZ(one, 10) / 1.3);
  EXPECT_NEAR(double(two.size()), 80.0 * 80.0, 81 * 2);  // one point per cell, not one per view
  ASSERT_TRUE(two.HasNormals());
  for (const auto& n : two.normals) EXPECT_NEAR(n.z(), 1, 1e-6);
}

TEST(Fusion, QualityWeightsTheMean) {
  std::mt19937 rng(2);
  const PointCloud good = NoisyPlane(0, 0, 1, rng, 100), bad = NoisyPlane(0.2, 0, 1, rng, 1);
  const PointCloud f = FuseViews({good, bad});
  for (const auto& p : f.positions) EXPECT_NEAR(p.z(), 0.2 / 101.0, 1e-5);
}

TEST(Fusion, TheTwoFacesOfAThinWallStayApart) {
  std::mt19937 rng(3);
  const PointCloud outside = NoisyPlane(0.1, 0, 1, rng), inside = NoisyPlane(0.3, 0, -1, rng);
  const PointCloud f = FuseViews({outside, inside}, {.cell_mm = 1.0});
  long up = 0, down = 0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f.normals[k].z() > 0) {
      ++up;
      EXPECT_NEAR(f.positions[k].z(), 0.1, 1e-5);
    } else {
      ++down;
      EXPECT_NEAR(f.positions[k].z(), 0.3, 1e-5);
    }
  }
  EXPECT_EQ(up, down);
  EXPECT_GT(up, 1000);
}

TEST(Fusion, ViewsWithoutNormalsAreRefused) {
  PointCloud c;
  c.positions.emplace_back(0, 0, 0);
  EXPECT_THROW(FuseViews({c}), InputError);
  EXPECT_THROW(FuseViews({}, {.cell_mm = 0}), InputError);
}

}  // namespace
}  // namespace sherd
