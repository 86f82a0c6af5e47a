// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/contour_match.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/imgproc.hpp>

#include "common/base/error.h"
#include "common/geometry/knn.h"

namespace sherd {

using Eigen::Vector3d;

void ContourMatchOptions::Check() const {
  SHERD_CHECK_INPUT(segment >= 12 && anchor_shift >= 1 && ltsa_neighbours >= 4 && ltsa_neighbours <= segment,
                    "contour matching: segment >= 12 steps, anchor shift >= 1, 4 <= LTSA neighbours <= segment");
  SHERD_CHECK_INPUT(tau >= 0 && tau < 1, "contour matching: tau must be in [0, 1)");
  SHERD_CHECK_INPUT(candidates >= 1 && extend >= 1 && max_segment >= segment, "contour matching: search bounds");
  SHERD_CHECK_INPUT(reach > 0 && axis_deg > 0 && axis_deg < 90 && icp_iterations >= 1, "contour matching: tolerances");
}

Eigen::MatrixXd Ltsa(const std::vector<Vector3d>& x, int d, int k) {
  const int m = int(x.size());
  k = std::min(k, m);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(m, m);
  for (int i = 0; i < m; ++i) {
    // Local coordinates: the neighbourhood's principal directions (its SVD's left vectors).
    const int lo = std::clamp(i - k / 2, 0, m - k);
    Eigen::MatrixXd X(k, 3);
    for (int j = 0; j < k; ++j) X.row(j) = x[std::size_t(lo + j)].transpose();
    X.rowwise() -= X.colwise().mean();
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(X, Eigen::ComputeThinU);
    Eigen::MatrixXd G(k, d + 1);
    G.col(0).setConstant(1 / std::sqrt(double(k)));
    G.rightCols(d) = svd.matrixU().leftCols(d);
    B.block(lo, lo, k, k) += Eigen::MatrixXd::Identity(k, k) - G * G.transpose();
  }
  // The alignment's d + 1 smallest eigenvectors span the constant and the embedding; the
  // solver may return any basis of a (near-)degenerate space, so the constant is taken out
  // of all d + 1 explicitly and the embedding is the rest's principal d directions.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(B);
  Eigen::MatrixXd v = es.eigenvectors().leftCols(d + 1);
  v.rowwise() -= v.colwise().mean();
  const Eigen::JacobiSVD<Eigen::MatrixXd> basis(v, Eigen::ComputeThinU);
  Eigen::MatrixXd t = basis.matrixU().leftCols(d) * std::sqrt(double(m));
  if (d != 2) return t;
  // Within the plane, the first coordinate along the points' order (their arc length).
  Eigen::VectorXd order = Eigen::VectorXd::LinSpaced(m, 0, m - 1);
  order.array() -= order.mean();
  const Eigen::Vector2d along = (t.transpose() * order).normalized();
  Eigen::Matrix2d turn;
  turn << along.x(), -along.y(), along.y(), along.x();
  return t * turn;
}

Raster RasterisePolygon(const Eigen::MatrixXd& p) {
  constexpr int kShift = 4;
  std::vector<cv::Point> pts;
  for (int i = 0; i < p.rows(); ++i)
    pts.emplace_back(int(std::lround((p(i, 0) + 2.5) / 5 * 64 * (1 << kShift))),
                     int(std::lround((p(i, 1) + 2.5) / 5 * 64 * (1 << kShift))));
  cv::Mat img(64, 64, CV_8U, cv::Scalar(0));
  const std::vector<std::vector<cv::Point>> polys{pts};
  cv::fillPoly(img, polys, cv::Scalar(1), cv::LINE_8, kShift);
  Raster r{};
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      if (img.at<std::uint8_t>(y, x)) r[std::size_t(y)] |= std::uint64_t(1) << x;
  return r;
}

double RasterIoU(const Raster& a, const Raster& b) {
  int inter = 0, uni = 0;
  for (std::size_t i = 0; i < a.size(); ++i) inter += std::popcount(a[i] & b[i]), uni += std::popcount(a[i] | b[i]);
  return uni > 0 ? double(inter) / uni : 0;
}

namespace {

}  // namespace

Eigen::MatrixXd AlignEmbedding(const Eigen::MatrixXd& from, const Eigen::MatrixXd& to) {
  // Orthogonal Procrustes: the 2 x 2 rotation or reflection taking `from` nearest `to`.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(from.transpose() * to, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return from * (svd.matrixU() * svd.matrixV().transpose());
}

SegmentIoU CompareEmbeddings(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  SegmentIoU out;
  const Raster ra = RasterisePolygon(a);
  for (int rev = 0; rev < 2 && a.rows() == b.rows(); ++rev) {
    const Eigen::MatrixXd br = rev ? Eigen::MatrixXd(b.colwise().reverse()) : b;
    const double iou = RasterIoU(ra, RasterisePolygon(AlignEmbedding(br, a)));
    if (iou > out.iou) out = {iou, rev == 1};
  }
  return out;
}

std::vector<int> MinimumSpanningTree(int nodes, const std::vector<ScoredEdge>& edges, double tau) {
  std::vector<int> order(edges.size());
  std::iota(order.begin(), order.end(), 0);
  // Lowest non-matching weight first: highest score; ties keep the edges' order.
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return edges[std::size_t(x)].score > edges[std::size_t(y)].score; });
  std::vector<int> root(std::size_t(std::max(nodes, 0)));
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int x) {
    while (root[std::size_t(x)] != x) x = root[std::size_t(x)] = root[std::size_t(root[std::size_t(x)])];
    return x;
  };
  std::vector<int> taken;
  for (int e : order) {
    const ScoredEdge& s = edges[std::size_t(e)];
    if (s.score <= tau || s.a < 0 || s.b < 0 || s.a >= nodes || s.b >= nodes) continue;
    const int ra = find(s.a), rb = find(s.b);
    if (ra == rb) continue;
    root[std::size_t(ra)] = rb;
    taken.push_back(e);
  }
  return taken;
}

}  // namespace sherd
