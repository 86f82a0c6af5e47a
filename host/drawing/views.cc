// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/drawing/views.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <unordered_set>

namespace sherd {
namespace {

// Unit vector `v` made perpendicular to `axis`; zero if it is (nearly) parallel.
Eigen::Vector3d Across(const Eigen::Vector3d& v, const Eigen::Vector3d& axis) {
  const Eigen::Vector3d w = v - v.dot(axis) * axis;
  return w.norm() < 0.1 * v.norm() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(w.normalized());
}

Eigen::Matrix3d Covariance(const PointCloud& s) {
  const Eigen::Vector3d c = Centroid(s.positions);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : s.positions) {
    const Eigen::Vector3d d = p.cast<double>() - c;
    cov += d * d.transpose();
  }
  return cov / double(std::max<std::size_t>(1, s.size()));
}

// The depth map of one view: each pixel the nearest surface's depth (larger is nearer).
struct DepthMap {
  cv::Mat depth;  // CV_32F, -inf where nothing is
  double px = 1, x0 = 0, y1 = 0;
  bool Pixel(const Eigen::Vector2d& q, int* col, int* row) const {
    *col = int(std::floor((q.x() - x0) / px)), *row = int(std::floor((y1 - q.y()) / px));
    return *col >= 0 && *row >= 0 && *col < depth.cols && *row < depth.rows;
  }
  Eigen::Vector2d Centre(int col, int row) const { return {x0 + (col + 0.5) * px, y1 - (row + 0.5) * px}; }
};

Eigen::Vector3d Project(const ViewFrame& v, const Eigen::Vector3f& p) {
  const Eigen::Vector3d q = p.cast<double>();
  return {q.dot(v.right), q.dot(v.up), q.dot(v.towards)};
}

DepthMap Splat(const PointCloud& s, double spacing, const ViewFrame& v, double radius) {
  DepthMap m;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = -lo;
  for (const auto& p : s.positions) {
    const Eigen::Vector3d q = Project(v, p);
    lo = lo.cwiseMin(q.head<2>()), hi = hi.cwiseMax(q.head<2>());
  }
  lo.array() -= 3 * spacing, hi.array() += 3 * spacing;
  m.px = std::max(spacing / 2, (hi - lo).maxCoeff() / 3000);
  m.x0 = lo.x(), m.y1 = hi.y();
  m.depth = cv::Mat(int(std::ceil((hi.y() - lo.y()) / m.px)), int(std::ceil((hi.x() - lo.x()) / m.px)), CV_32F,
                    cv::Scalar(-INFINITY));
  const int r = std::max(1, int(std::round(radius / m.px)));
  for (const auto& p : s.positions) {
    const Eigen::Vector3d q = Project(v, p);
    int c0, r0;
    m.Pixel(q.head<2>(), &c0, &r0);
    for (int dr = -r; dr <= r; ++dr)
      for (int dc = -r; dc <= r; ++dc) {
        const int rr = r0 + dr, cc = c0 + dc;
        if (dr * dr + dc * dc > r * r || rr < 0 || cc < 0 || rr >= m.depth.rows || cc >= m.depth.cols) continue;
        float& d = m.depth.at<float>(rr, cc);
        d = std::max(d, float(q.z()));
      }
  }
  return m;
}

std::vector<Stroke> Outline(const DepthMap& m, double spacing, double min_size) {
  cv::Mat mask = m.depth > -INFINITY;
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  std::vector<Stroke> out;
  const double min_area = std::pow(min_size * spacing / m.px, 2);
  for (const auto& c : contours) {
    if (std::abs(cv::contourArea(c)) < min_area) continue;
    std::vector<cv::Point> simple;
    cv::approxPolyDP(c, simple, 0.7, true);
    Stroke s{StrokeStyle::kOutline, {}, true};
    for (const auto& q : simple) s.points.push_back(m.Centre(q.x, q.y));
    out.push_back(std::move(s));
  }
  return out;
}

// Pixels nearer than a neighbour by more than `jump`: the near side of an occluding contour.
std::vector<Stroke> Contours(const DepthMap& m, double spacing, double jump, double min_size) {
  std::vector<Eigen::Vector3f> pts;
  for (int r = 0; r < m.depth.rows; ++r)
    for (int c = 0; c < m.depth.cols; ++c) {
      const float d = m.depth.at<float>(r, c);
      if (!std::isfinite(d)) continue;
      bool edge = false;
      static const int kSteps[4][2] = {{0, 1}, {1, 0}, {0, -1}, {-1, 0}};
      for (const auto& step : kSteps) {
        const int rr = r + step[0], cc = c + step[1];
        if (rr < 0 || cc < 0 || rr >= m.depth.rows || cc >= m.depth.cols) continue;
        const float e = m.depth.at<float>(rr, cc);
        edge |= std::isfinite(e) && d - e > jump;
      }
      if (edge) pts.push_back(Eigen::Vector3f(float(c), float(r), 0));
    }
  std::vector<Stroke> out;
  for (const auto& line : LinkPoints(pts, 1.5, min_size * spacing / m.px)) {
    Stroke s{StrokeStyle::kContour, {}, false};
    for (std::size_t k = 0; k < line.size(); k += 2) s.points.push_back(m.Centre(int(line[k].x()), int(line[k].y())));
    s.points.push_back(m.Centre(int(line.back().x()), int(line.back().y())));
    out.push_back(std::move(s));
  }
  return out;
}

bool Visible(const DepthMap& m, const Eigen::Vector3d& q, double tol) {
  int c, r;
  if (!m.Pixel(q.head<2>(), &c, &r)) return false;
  return q.z() >= m.depth.at<float>(r, c) - tol;
}

StrokeStyle StyleOf(LineKind k) {
  return k == LineKind::kRidge ? StrokeStyle::kRidge : k == LineKind::kValley ? StrokeStyle::kValley : StrokeStyle::kBreak;
}

// The runs of a line's points that are in sight, as strokes.
void VisibleRuns(const DepthMap& m, const FeatureLine& line, const ViewFrame& v, double tol, std::vector<Stroke>* out) {
  Stroke run{StyleOf(line.kind), {}, false};
  auto flush = [&] {
    if (run.points.size() >= 3) out->push_back(run);
    run.points.clear();
  };
  for (const auto& p : line.points) {
    const Eigen::Vector3d q = Project(v, p);
    if (Visible(m, q, tol)) {
      run.points.push_back(q.head<2>());
    } else {
      flush();
    }
  }
  flush();
}

std::vector<Eigen::Vector2d> Stipple(const PointCloud& s, const std::vector<std::uint8_t>& fracture, const DepthMap& m,
                                     const ViewFrame& v, double cell, double tol) {
  std::vector<Eigen::Vector2d> dots;
  std::unordered_set<long long> taken;
  for (std::size_t i = 0; i < fracture.size(); ++i) {
    if (!fracture[i]) continue;
    const Eigen::Vector3d q = Project(v, s.positions[i]);
    if (!Visible(m, q, tol)) continue;
    const long long key = (long long)(std::floor(q.x() / cell)) * 1000003LL + (long long)(std::floor(q.y() / cell));
    if (taken.insert(key).second) dots.push_back(q.head<2>());
  }
  return dots;
}

}  // namespace

std::vector<ViewFrame> ChooseViews(const PointCloud& s, const Eigen::Vector3d& up_in, const Eigen::Vector3d& outward) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(Covariance(s));
  const Eigen::Matrix3d e = eig.eigenvectors();  // columns by increasing variance
  Eigen::Vector3d up = up_in.norm() > 0 ? Eigen::Vector3d(up_in.normalized()) : Eigen::Vector3d(e.col(2));
  if (up.z() < 0) up = -up;  // the file's +z is up for a scan (the turntable's axis)
  Eigen::Vector3d towards = outward.norm() > 0 ? Across(outward, up) : Eigen::Vector3d::Zero();
  if (towards.isZero()) {
    // The plane across `up`: its least spread direction faces the viewer, so the widest
    // extent (a vessel's handles) lies across the view.
    const Eigen::Vector3d a = Across(e.col(2), up), b = Across(e.col(1), up);
    const Eigen::Vector3d wide = a.isZero() ? b : a;
    towards = up.cross(wide).normalized();
    if (!outward.isZero() && towards.dot(outward) < 0) towards = -towards;
  }
  const Eigen::Vector3d right = up.cross(towards);
  return {{"front", right, up, towards}, {"side", -towards, up, right}, {"top", right, -towards, up}};
}

Panel DrawView(const PointCloud& s, double spacing, const std::vector<FeatureLine>& lines,
               const std::vector<std::uint8_t>& fracture, const ViewFrame& v, const ViewOptions& o) {
  Panel p;
  p.title = v.name;
  if (s.empty()) return p;
  const DepthMap m = Splat(s, spacing, v, o.splat * spacing);
  const double tol = o.hidden_tol * spacing;
  p.strokes = Outline(m, spacing, o.min_size);
  for (auto& c : Contours(m, spacing, o.jump * spacing, o.min_size)) p.strokes.push_back(std::move(c));
  for (const auto& line : lines) VisibleRuns(m, line, v, tol, &p.strokes);
  if (!fracture.empty()) p.stipple = Stipple(s, fracture, m, v, o.stipple * spacing, tol);
  p.Fit();
  return p;
}

}  // namespace sherd
