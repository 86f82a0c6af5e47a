// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Outlier removal for partial clouds: statistical (mean distance to the k nearest
// neighbours against the cloud's distribution of it), radius (too few neighbours within
// r), small non-connected groups (components of the r-neighbourhood graph below a size),
// and the improved k-means method of Sherd's terracotta reference (layering, k-means with
// the weighted distance ratio choosing the class count, distance-to-centre cut; see
// kmeans_denoise.cc). Each returns a keep mask.

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"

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
  double radius_mm = 1.5;  // points closer than this are connected (~7 point spacings on the rig)
  int min_size = 50;       // components with fewer points go
  void Check() const;
};

// Paper 000 §3.3-3.4. K_r is the paper's one tuning knob: a smaller K_r removes more.
struct KMeansOptions {
  int points_per_layer = 3000;  // §3.4.1: slabs along the cloud's main axis of about this many points
  int min_classes = 4;          // §3.4.2: the class count c of each layer is the one in
  int max_classes = 12;         //   [min, max] with the largest mean eq. (9) ratio
  double k_r = 2.0;             // eq. (2): points beyond K_r x the cluster's mean weighted distance go
  int iterations = 10;          // k-means (OpenCV, k-means++ seeding) per candidate c
  int attempts = 1;
  std::uint64_t seed = 1;       // the result is the same for a seed, whatever the thread count
  void Check() const;
};
struct KMeansReport {
  int layers = 0;
  long clusters = 0;
  double mean_classes = 0;  // chosen c, averaged over the layers
  double mean_dbw = 0;      // eq. (9) of the chosen clustering, averaged over the layers
};

std::vector<std::uint8_t> StatisticalKeep(const PointCloud& cloud, const StatisticalOptions& options = {});
std::vector<std::uint8_t> RadiusKeep(const PointCloud& cloud, const RadiusOptions& options = {});
std::vector<std::uint8_t> ComponentKeep(const PointCloud& cloud, const ComponentOptions& options = {});

std::vector<std::uint8_t> KMeansKeep(const PointCloud& cloud, const KMeansOptions& options = {},
                                     KMeansReport* report = nullptr);

// The points whose mask entry is non-zero, with their attributes.
PointCloud Select(const PointCloud& cloud, const std::vector<std::uint8_t>& keep);

}  // namespace sherd
