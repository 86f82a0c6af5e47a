// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Labelled clouds for the outlier-removal tests: a scanned-like surface, scattered
// outliers and small outlier clusters, and precision/recall of a keep mask against them.
#include <cstdint>
#include <random>
#include <vector>

#include "common/geometry/geometry.h"

namespace sherd::testing {

struct Labelled {
  PointCloud cloud;
  std::vector<std::uint8_t> outlier;
};

// A gently curved 60 x 60 mm surface sampled every 0.25 mm with 0.02 mm noise, plus
// scattered points 3 to 13 mm off it and clusters of 12 points floating above it.
inline Labelled MakeScene(int scattered, int clusters) {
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

inline PR Score(const Labelled& s, const std::vector<std::uint8_t>& keep) {
  long tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    const bool removed = !keep[i];
    tp += removed && s.outlier[i];
    fp += removed && !s.outlier[i];
    fn += !removed && s.outlier[i];
  }
  return {tp + fp ? double(tp) / (tp + fp) : 1.0, tp + fn ? double(tp) / (tp + fn) : 1.0};
}

}  // namespace sherd::testing
