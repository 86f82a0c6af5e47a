// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Outlier removal for partial clouds: statistical (mean distance to the k nearest
// neighbours against the cloud's distribution of it), radius (too few neighbours within
// r), and small non-connected groups (components of the r-neighbourhood graph below a
// size). Each returns a keep mask; queries run in parallel over a shared k-d tree.

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry.h"

namespace sherd {

struct StatisticalOptions {
  int k = 16;
  double std_ratio = 2.0;  // outlier beyond mean + std_ratio * std of the k-NN mean distance
  void Check() const;
};
struct RadiusOptions {
  double radius_mm = 1.0;
  int min_neighbors = 6;  // not counting the point itself
  void Check() const;
};
struct ComponentOptions {
  double radius_mm = 1.0;  // points closer than this are connected
  int min_size = 200;      // components with fewer points go
  void Check() const;
};

std::vector<std::uint8_t> StatisticalKeep(const PointCloud& cloud, const StatisticalOptions& options = {});
std::vector<std::uint8_t> RadiusKeep(const PointCloud& cloud, const RadiusOptions& options = {});
std::vector<std::uint8_t> ComponentKeep(const PointCloud& cloud, const ComponentOptions& options = {});

// The points whose mask entry is non-zero, with their attributes.
PointCloud Select(const PointCloud& cloud, const std::vector<std::uint8_t>& keep);

}  // namespace sherd
