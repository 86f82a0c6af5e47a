// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/geometry/knn.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace sherd {
namespace {

TEST(Knn, MatchesBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-100, 100);
  std::vector<Eigen::Vector3f> pts(5000);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  const KnnIndex index(pts);
  EXPECT_EQ(index.size(), pts.size());
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  for (int q = 0; q < 50; ++q) {
    const Eigen::Vector3f query(u(rng), u(rng), u(rng));
    std::vector<std::pair<float, std::uint32_t>> all;
    for (std::uint32_t i = 0; i < pts.size(); ++i) all.emplace_back((pts[i] - query).squaredNorm(), i);
    std::sort(all.begin(), all.end());
    index.Knn(query, 16, &idx, &d2);
    ASSERT_EQ(idx.size(), 16u);
    for (int k = 0; k < 16; ++k) {
      EXPECT_EQ(idx[k], all[k].second);
      EXPECT_FLOAT_EQ(d2[k], all[k].first);
    }
    index.Radius(query, 12.f, &idx, &d2);
    const auto within = std::count_if(all.begin(), all.end(), [](const auto& a) { return a.first <= 144.f; });
    EXPECT_EQ(static_cast<long>(idx.size()), within);
    EXPECT_TRUE(std::is_sorted(d2.begin(), d2.end()));
    // In no set order: the same points, each with its own distance.
    std::vector<std::uint32_t> any_idx;
    std::vector<float> any_d2;
    index.Radius(query, 12.f, &any_idx, &any_d2, false);
    ASSERT_EQ(any_idx.size(), idx.size());
    for (std::size_t k = 0; k < any_idx.size(); ++k)
      EXPECT_FLOAT_EQ(any_d2[k], (pts[any_idx[k]] - query).squaredNorm());
    std::sort(any_idx.begin(), any_idx.end());
    std::vector<std::uint32_t> sorted_idx = idx;
    std::sort(sorted_idx.begin(), sorted_idx.end());
    EXPECT_EQ(any_idx, sorted_idx);
    float nd;
    EXPECT_EQ(index.Nearest(query, &nd), all[0].second);
    // Bounded: the same nearest when it is within the bound, nothing when it is not.
    std::uint32_t j = 0;
    float jd = 0;
    ASSERT_TRUE(index.NearestWithin(query, all[0].first * 1.01f, &j, &jd));
    EXPECT_EQ(j, all[0].second);
    EXPECT_FLOAT_EQ(jd, all[0].first);
    EXPECT_FALSE(index.NearestWithin(query, all[0].first * 0.99f, &j, &jd));
  }
}

// Large sets are split into two trees at the median of their longest side: answers must not
// change, least of all for queries by the split and for points lying on it.
TEST(Knn, LargeSetsSplitWithoutChangingAnswers) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-100, 100);
  std::uniform_int_distribution<int> cell(-60, 60);
  std::vector<Eigen::Vector3f> pts(120000);
  // Half on a lattice (many points exactly on any split plane), half anywhere, longest along x.
  for (std::size_t i = 0; i < pts.size(); ++i)
    pts[i] = i % 2 ? Eigen::Vector3f(2 * u(rng), u(rng), u(rng))
                   : Eigen::Vector3f(float(3 * cell(rng)), float(cell(rng)), float(cell(rng)));
  const KnnIndex index(pts);
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  for (int q = 0; q < 60; ++q) {
    // Queries near x = 0, where the split falls.
    const Eigen::Vector3f query(0.05f * u(rng), u(rng), u(rng));
    std::vector<std::pair<float, std::uint32_t>> all;
    for (std::uint32_t i = 0; i < pts.size(); ++i) all.emplace_back((pts[i] - query).squaredNorm(), i);
    std::sort(all.begin(), all.end());
    float nd = 0;
    index.Nearest(query, &nd);
    EXPECT_FLOAT_EQ(nd, all[0].first);
    index.Knn(query, 12, &idx, &d2);
    ASSERT_EQ(idx.size(), 12u);
    for (int k = 0; k < 12; ++k) {
      EXPECT_FLOAT_EQ(d2[k], all[k].first);
      EXPECT_FLOAT_EQ((pts[idx[k]] - query).squaredNorm(), all[k].first);
    }
    index.Radius(query, 6.f, &idx, &d2);
    const auto within = std::count_if(all.begin(), all.end(), [](const auto& a) { return a.first <= 36.f; });
    EXPECT_EQ(static_cast<long>(idx.size()), within);
    EXPECT_TRUE(std::is_sorted(d2.begin(), d2.end()));
    for (std::size_t k = 0; k < idx.size(); ++k) EXPECT_FLOAT_EQ((pts[idx[k]] - query).squaredNorm(), d2[k]);
    std::uint32_t j = 0;
    float jd = 0;
    ASSERT_TRUE(index.NearestWithin(query, all[0].first * 1.01f, &j, &jd));
    EXPECT_FLOAT_EQ((pts[j] - query).squaredNorm(), all[0].first);
  }
}

TEST(Knn, SmallSets) {
  std::vector<Eigen::Vector3f> pts = {{0, 0, 0}, {1, 0, 0}};
  const KnnIndex index(pts);
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  index.Knn({0.9f, 0, 0}, 5, &idx, &d2);
  ASSERT_EQ(idx.size(), 2u);
  EXPECT_EQ(idx[0], 1u);
  std::vector<Eigen::Vector3f> none;
  const KnnIndex empty(none);
  EXPECT_THROW(empty.Nearest({0, 0, 0}), std::exception);
  std::uint32_t j = 7;
  float jd = 0;
  EXPECT_FALSE(empty.NearestWithin({0, 0, 0}, 1e9f, &j, &jd));
  EXPECT_EQ(j, 7u);
}

}  // namespace
}  // namespace sherd
