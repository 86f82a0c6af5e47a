// SPDX-License-Identifier: GPL-3.0-or-later
// The improved k-means outlier removal of paper 000 (terracotta fragments), §3.3-3.4:
//  1. layering (§3.4.1): the cloud is cut into slabs along its main axis, so each
//     clustering sees one band of the surface and the classes follow its topology;
//  2. clustering (§3.4.2): each slab is clustered by k-means for every class count c in a
//     range, and the c with the largest mean inter-/intra-class weighted distance ratio
//     dbw (eqs. 5-9) is kept - the paper's "improved" choice of c;
//  3. removal (§3.4.3): in each cluster the weighted distance of a point to the centre
//     (eqs. 10-11) is compared with the cluster's mean of it; points beyond K_r x the mean
//     go (eq. 2).
// The paper gives the formulas, not what a cosine of two points is measured from: we take
// the slab's centroid as origin (coordinates from the scanner's origin would make every
// cosine ~1 and the weights meaningless). The distances in eqs. (7)-(8) are read as
// squared, the k-means error-sum-of-squares criterion the section starts from; then
// every sum over a class has a closed form in the class's sums and eq. (9) costs O(n c)
// per slab, not O(n^2).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <Eigen/Eigenvalues>
#include <atomic>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>

#include "common/base/error.h"
#include "common/filters/denoise.h"

namespace sherd {

void KMeansOptions::Check() const {
  SHERD_CHECK_INPUT(points_per_layer >= 16, "k-means denoising: points per layer must be >= 16");
  SHERD_CHECK_INPUT(min_classes >= 2 && max_classes >= min_classes && max_classes <= 64,
                    "k-means denoising: class counts must satisfy 2 <= min <= max <= 64");
  SHERD_CHECK_INPUT(k_r > 0, "k-means denoising: K_r must be positive");
  SHERD_CHECK_INPUT(iterations >= 1 && attempts >= 1, "k-means denoising: iterations and attempts must be >= 1");
}

namespace {

Eigen::Vector3d MainAxis(const std::vector<Eigen::Vector3f>& p) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : p) mean += x.cast<double>();
  mean /= double(p.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& x : p) {
    const Eigen::Vector3d d = x.cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  return eig.eigenvectors().col(2);  // eigenvalues ascend
}

struct ClassSums {
  Eigen::Vector3d unit = Eigen::Vector3d::Zero();  // sum of unit vectors (for the mean cosines)
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double squares = 0;
  int n = 0;
};

Eigen::Vector3d Unit(const Eigen::Vector3d& x) {
  const double r = x.norm();
  return r > 0 ? Eigen::Vector3d(x / r) : Eigen::Vector3d::Zero();
}

// Sum over a class of |x_p - x|^2.
double SumSquaredDistances(const ClassSums& s, const Eigen::Vector3d& x) {
  return s.squares - 2 * x.dot(s.sum) + s.n * x.squaredNorm();
}

// Mean over the slab's points of eq. (9): point i of class j against the nearest other
// class k, dbw = (w1 / n_k) sum_p |x_p^k - x_i|^2 / ((w2 / (n_j - 1)) sum_{q!=i} |x_q^j - x_i|^2)
// with w1 the mean cosine between x_i and the points of k (eq. 5) and w2 that between
// x_i and the other points of j (eq. 6). Points with a non-positive weight (a class
// wrapped round the origin) carry no ratio and are left out of the mean.
double MeanDbw(const std::vector<Eigen::Vector3d>& x, const cv::Mat& labels, const cv::Mat& centers, int c) {
  std::vector<ClassSums> s(c);
  for (std::size_t i = 0; i < x.size(); ++i) {
    auto& cs = s[labels.at<int>(int(i))];
    cs.unit += Unit(x[i]);
    cs.sum += x[i];
    cs.squares += x[i].squaredNorm();
    ++cs.n;
  }
  double total = 0;
  long count = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const int j = labels.at<int>(int(i));
    if (s[j].n < 2) continue;
    int k = -1;
    double best = 1e300;
    for (int m = 0; m < c; ++m) {
      if (m == j || s[m].n == 0) continue;
      const Eigen::Vector3d cm(centers.at<float>(m, 0), centers.at<float>(m, 1), centers.at<float>(m, 2));
      const double d = (cm - x[i]).squaredNorm();
      if (d < best) best = d, k = m;
    }
    if (k < 0) continue;
    const Eigen::Vector3d u = Unit(x[i]);
    const double w1 = u.dot(s[k].unit) / s[k].n;                       // eq. (5)
    const double w2 = (u.dot(s[j].unit) - u.squaredNorm()) / (s[j].n - 1);  // eq. (6)
    const double db = w1 / s[k].n * SumSquaredDistances(s[k], x[i]);   // eq. (7)
    const double dw = w2 / (s[j].n - 1) * SumSquaredDistances(s[j], x[i]);  // eq. (8)
    if (w1 <= 0 || w2 <= 0 || dw <= 0) continue;
    total += db / dw;  // eq. (9)
    ++count;
  }
  return count > 0 ? total / double(count) : 0;
}

struct LayerOutcome {
  int classes = 0;
  double dbw = 0;
};

LayerOutcome CleanLayer(const std::vector<Eigen::Vector3f>& points, const std::uint32_t* members, int n,
                        const KMeansOptions& o, std::uint64_t seed, std::uint8_t* keep) {
  LayerOutcome out;
  if (n < 2 * o.min_classes) return out;  // too few to cluster: nothing is judged an outlier
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) centroid += points[members[i]].cast<double>();
  centroid /= n;
  std::vector<Eigen::Vector3d> x(n);
  cv::Mat data(n, 3, CV_32F);
  for (int i = 0; i < n; ++i) {
    x[i] = points[members[i]].cast<double>() - centroid;
    for (int q = 0; q < 3; ++q) data.at<float>(i, q) = float(x[i][q]);
  }
  cv::Mat labels, centers, best_labels, best_centers;
  const cv::TermCriteria stop(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, o.iterations, 1e-3);
  const int max_c = std::min(o.max_classes, n / 2);
  out.dbw = -1;
  for (int c = o.min_classes; c <= max_c; ++c) {
    cv::theRNG() = cv::RNG(seed * 0x9E3779B97F4A7C15ull + std::uint64_t(c));  // thread-local in OpenCV
    cv::kmeans(data, c, labels, stop, o.attempts, cv::KMEANS_PP_CENTERS, centers);
    const double dbw = MeanDbw(x, labels, centers, c);
    if (dbw > out.dbw) {
      out = {c, dbw};
      best_labels = labels.clone();
      best_centers = centers.clone();
    }
  }
  if (best_labels.empty()) return out;
  // §3.4.3 per cluster: d_i = w_k |x_i - c| (eq. 10), w_k the mean cosine between the
  // cluster's points and its centre (eq. 11). w_k is one number per cluster, so it scales
  // d_i and their mean alike; a non-positive one (a centre at the origin) is taken as 1.
  std::vector<double> w(out.classes, 0), mean_d(out.classes, 0);
  std::vector<int> count(out.classes, 0);
  auto centre = [&](int k) {
    return Eigen::Vector3d(best_centers.at<float>(k, 0), best_centers.at<float>(k, 1), best_centers.at<float>(k, 2));
  };
  for (int i = 0; i < n; ++i) {
    const int k = best_labels.at<int>(i);
    w[k] += Unit(x[i]).dot(Unit(centre(k)));
    mean_d[k] += (x[i] - centre(k)).norm();
    ++count[k];
  }
  for (int k = 0; k < out.classes; ++k) {
    if (count[k] == 0) continue;
    w[k] /= count[k];
    if (w[k] <= 1e-9) w[k] = 1;
    mean_d[k] = w[k] * mean_d[k] / count[k];  // the mean weighted distance
  }
  for (int i = 0; i < n; ++i) {
    const int k = best_labels.at<int>(i);
    const double d = w[k] * (x[i] - centre(k)).norm();
    keep[members[i]] = d <= o.k_r * mean_d[k];  // eq. (2)
  }
  return out;
}

}  // namespace

std::vector<std::uint8_t> KMeansKeep(const PointCloud& c, const KMeansOptions& o, KMeansReport* report) {
  o.Check();
  const std::size_t n = c.size();
  std::vector<std::uint8_t> keep(n, 1);
  if (report) *report = {};
  if (n < 2 * std::size_t(o.min_classes)) return keep;
  SHERD_CHECK_INPUT(n < (std::size_t(1) << 31), "k-means denoising: cloud of ", n, " points is too large");
  const Eigen::Vector3f axis = MainAxis(c.positions).cast<float>();
  std::vector<float> height(n);
  for (std::size_t i = 0; i < n; ++i) height[i] = axis.dot(c.positions[i]);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  tbb::parallel_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return height[a] < height[b] || (height[a] == height[b] && a < b);
  });
  const int layers = int(std::max<std::size_t>(1, (n + o.points_per_layer / 2) / o.points_per_layer));
  std::vector<LayerOutcome> outcome(layers);
  tbb::parallel_for(0, layers, [&](int l) {
    const std::size_t begin = n * std::size_t(l) / layers, end = n * std::size_t(l + 1) / layers;
    outcome[l] = CleanLayer(c.positions, order.data() + begin, int(end - begin), o, o.seed + std::uint64_t(l),
                            keep.data());
  });
  if (report) {
    report->layers = layers;
    for (const auto& lo : outcome) {
      report->clusters += lo.classes;
      report->mean_dbw += lo.dbw / layers;
    }
    report->mean_classes = double(report->clusters) / layers;
  }
  return keep;
}

}  // namespace sherd
