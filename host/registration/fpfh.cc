// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/fpfh.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "common/base/error.h"

namespace sherd {

namespace {

constexpr int kBins = 11;

int Bin(double v, double lo, double hi) { return std::clamp(int(std::floor(kBins * (v - lo) / (hi - lo))), 0, kBins - 1); }

// The three angles of a point pair in the Darboux frame of the point whose normal is the
// more nearly along the line joining them (so the features do not depend on the order).
bool PairFeatures(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2,
                  const Eigen::Vector3f& n2, int* bins) {
  Eigen::Vector3f d = p2 - p1;
  const float len = d.norm();
  if (len <= 0) return false;
  d /= len;
  Eigen::Vector3f u = n1, other = n2;
  float phi = n1.dot(d);
  if (std::acos(std::min(1.0f, std::abs(n1.dot(d)))) > std::acos(std::min(1.0f, std::abs(n2.dot(d))))) {
    u = n2, other = n1, d = -d;
    phi = n2.dot(d);
  }
  Eigen::Vector3f v = d.cross(u);
  const float vn = v.norm();
  if (vn <= 1e-9f) return false;
  v /= vn;
  const Eigen::Vector3f w = u.cross(v);
  const double alpha = v.dot(other), theta = std::atan2(w.dot(other), u.dot(other));
  bins[0] = Bin(theta, -M_PI, M_PI);
  bins[1] = kBins + Bin(alpha, -1, 1);
  bins[2] = 2 * kBins + Bin(phi, -1, 1);
  return true;
}

void NormaliseThirds(Fpfh* h) {
  for (int s = 0; s < 3; ++s) {
    float sum = 0;
    for (int b = 0; b < kBins; ++b) sum += (*h)[std::size_t(s * kBins + b)];
    if (sum > 0)
      for (int b = 0; b < kBins; ++b) (*h)[std::size_t(s * kBins + b)] *= 100.0f / sum;
  }
}

}  // namespace

std::vector<Fpfh> ComputeFpfh(const PointCloud& cloud, const KnnIndex& index, double radius) {
  SHERD_CHECK_INPUT(cloud.HasNormals(), "FPFH: the cloud needs normals");
  SHERD_CHECK_INPUT(index.size() == cloud.size(), "FPFH: the index holds ", index.size(), " points, the cloud ", cloud.size());
  const std::size_t n = cloud.size();
  std::vector<Fpfh> spfh(n), fpfh(n);
  std::vector<std::vector<std::uint32_t>> neighbours(n);
  std::vector<std::vector<float>> dist(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    std::vector<float> d2;
    index.Radius(cloud.positions[i], float(radius), &neighbours[i], &d2);
    Fpfh h{};
    int bins[3];
    for (auto j : neighbours[i])
      if (j != i && PairFeatures(cloud.positions[i], cloud.normals[i], cloud.positions[j], cloud.normals[j], bins))
        for (int b : bins) h[std::size_t(b)] += 1;
    NormaliseThirds(&h);
    spfh[i] = h;
    dist[i].resize(d2.size());
    for (std::size_t k = 0; k < d2.size(); ++k) dist[i][k] = std::sqrt(d2[k]);
  });
  // FPFH(p) = SPFH(p) + the neighbours' SPFH weighted by 1 / distance (Rusu's eq. 4).
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    Fpfh h{};
    for (std::size_t k = 0; k < neighbours[i].size(); ++k) {
      const std::uint32_t j = neighbours[i][k];
      if (j == i || dist[i][k] <= 0) continue;
      const float w = 1.0f / dist[i][k];
      for (std::size_t b = 0; b < h.size(); ++b) h[b] += w * spfh[j][b];
    }
    NormaliseThirds(&h);
    for (std::size_t b = 0; b < h.size(); ++b) h[b] += spfh[i][b];
    fpfh[i] = h;
  });
  return fpfh;
}

}  // namespace sherd
