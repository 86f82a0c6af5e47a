// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/knn.h"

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
    float nd;
    EXPECT_EQ(index.Nearest(query, &nd), all[0].second);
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
}

}  // namespace
}  // namespace sherd
