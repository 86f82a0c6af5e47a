// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The registration tests' pose error: `deg` about a random axis through the object's middle
// (75 mm above the platter) and `mm` in a random direction, in the object frame.
#include <random>

#include "common/geometry/transform.h"

namespace sherd::testing {

inline Rigid3d Perturbation(std::mt19937& rng, double deg, double mm) {
  std::normal_distribution<double> g(0, 1);
  Rigid3d r = Rigid3d::Identity();
  r.linear() = Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized()).toRotationMatrix();
  const Eigen::Vector3d c(0, 0, 75);
  r.translation() = c - r.linear() * c + Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * mm;
  return r;
}

}  // namespace sherd::testing
