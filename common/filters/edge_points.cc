// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/filters/edge_points.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/base/error.h"

namespace sherd {

std::vector<std::uint32_t> EdgePointsOtsu(const PointCloud& cloud, const KnnIndex& index, int k, EdgePointsReport* report) {
  SHERD_CHECK_INPUT(k >= 3, "edge points: k must be >= 3");
  SHERD_CHECK_INPUT(index.size() == cloud.size(), "edge points: the index holds ", index.size(), " points, the cloud ",
                    cloud.size());
  const std::size_t n = cloud.size();
  std::vector<std::uint32_t> edges;
  if (n < std::size_t(k)) return edges;
  float zmin = cloud.positions[0].z(), zmax = zmin;
  for (const auto& p : cloud.positions) zmin = std::min(zmin, p.z()), zmax = std::max(zmax, p.z());
  const double zscale = zmax > zmin ? 255.0 / (zmax - zmin) : 0;
  // Grey level H in 1..256 rather than 0..255, so the lowest points still weigh in eq. 20.
  auto grey = [&](std::uint32_t i) { return 1.0 + std::floor((cloud.positions[i].z() - zmin) * zscale); };
  std::vector<float> d(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint32_t> idx;
    std::vector<float> d2;
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      index.Knn(cloud.positions[i], k, &idx, &d2);
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      double h = 0;
      for (auto j : idx) {
        const double w = grey(j);
        c += w * cloud.positions[j].cast<double>();
        h += w;
      }
      d[i] = float((cloud.positions[i].cast<double>() - c / h).norm());  // eq. 21
    }
  });
  const float dmax = *std::max_element(d.begin(), d.end());
  if (dmax <= 0) return edges;
  cv::Mat levels(1, int(n), CV_8U);
  for (std::size_t i = 0; i < n; ++i) levels.at<std::uint8_t>(0, int(i)) = std::uint8_t(std::lround(255.0 * d[i] / dmax));
  cv::Mat unused;
  const double t = cv::threshold(levels, unused, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);  // eqs. 12-19
  for (std::size_t i = 0; i < n; ++i)
    if (levels.at<std::uint8_t>(0, int(i)) > t) edges.push_back(std::uint32_t(i));
  if (report) report->threshold_mm = t * dmax / 255.0, report->edge_points = long(edges.size());
  return edges;
}

namespace {

bool OnBoundary(const PointCloud& cloud, const KnnIndex& index, std::size_t i, int k, double ratio,
                std::vector<std::uint32_t>* idx, std::vector<float>* d2) {
  index.Knn(cloud.positions[i], k, idx, d2);
  if (idx->size() < 3) return true;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (auto j : *idx) c += cloud.positions[j].cast<double>();
  c /= double(idx->size());
  const double radius = std::sqrt(double(d2->back()));
  return (cloud.positions[i].cast<double>() - c).norm() > ratio * radius;
}

}  // namespace

BoundaryTest::BoundaryTest(const PointCloud& cloud, const KnnIndex& index, int k, double ratio)
    : cloud_(&cloud), index_(&index), k_(k), ratio_(ratio), state_(cloud.size()) {
  SHERD_CHECK_INPUT(k >= 3, "boundary points: k must be >= 3");
  SHERD_CHECK_INPUT(index.size() == cloud.size(), "boundary points: the index holds ", index.size(),
                    " points, the cloud ", cloud.size());
}

bool BoundaryTest::operator()(std::uint32_t i) const {
  std::uint8_t s = state_[i].load(std::memory_order_relaxed);
  if (s == 0) {
    thread_local std::vector<std::uint32_t> idx;
    thread_local std::vector<float> d2;
    s = OnBoundary(*cloud_, *index_, i, k_, ratio_, &idx, &d2) ? 2 : 1;
    state_[i].store(s, std::memory_order_relaxed);
  }
  return s == 2;
}

}  // namespace sherd
