// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/thin_shell.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "common/base/error.h"
#include "common/geometry/knn.h"

namespace sherd {

void ShellSegmentOptions::Check() const {
  SHERD_CHECK_INPUT(edge_radius > 0 && edge_gap_deg > 0 && edge_gap_deg < 360, "thin shell: edge radius > 0, gap in (0, 360)");
}

namespace {

// The nearest point behind p (against its normal), facing the other way, not far off the
// line through p along the normal: its depth, or 0.
double DepthBehind(const PointCloud& c, const KnnIndex& index, std::size_t i, double reach, double spacing) {
  std::vector<std::uint32_t> nb;
  std::vector<float> d2;
  const Eigen::Vector3f p = c.positions[i], n = c.normals[i];
  index.Radius(p, float(reach), &nb, &d2, false);
  double best = 0;
  for (auto j : nb) {
    if (c.normals[j].dot(n) > -0.8f) continue;
    const Eigen::Vector3f d = p - c.positions[j];
    const double depth = d.dot(n), off = (d - depth * n).norm();
    if (depth > 0 && off < std::max(2 * spacing, 0.5 * depth) && (best == 0 || depth < best)) best = depth;
  }
  return best;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

ShellEstimate EstimateShell(const AnalysedFragment& f, double reach) {
  const PointCloud& c = f.sample;
  if (c.size() < 50 || !c.HasNormals()) return {};
  const KnnIndex index(c.positions);
  const std::size_t stride = std::max<std::size_t>(1, c.size() / 2000);
  std::vector<double> depth((c.size() + stride - 1) / stride);
  tbb::parallel_for(std::size_t(0), depth.size(), [&](std::size_t k) {
    depth[k] = DepthBehind(c, index, k * stride, reach * f.spacing_mm, f.spacing_mm);
  });
  std::vector<double> found;
  for (double d : depth)
    if (d > 0) found.push_back(d);
  return {Median(found), double(found.size()) / double(depth.size())};
}

std::vector<float> WallThickness(const AnalysedFragment& f, double reach) {
  const PointCloud& c = f.sample;
  std::vector<float> out(c.size(), 0);
  if (!c.HasNormals()) return out;
  const KnnIndex index(c.positions);
  tbb::parallel_for(std::size_t(0), c.size(),
                    [&](std::size_t i) { out[i] = float(DepthBehind(c, index, i, reach * f.spacing_mm, f.spacing_mm)); });
  return out;
}

namespace {

// The median wall of `from`'s points that the pose lays near `to`'s break.
double WallNear(const AnalysedFragment& from, const std::vector<float>& wall, const KnnIndex& to_break,
                const Rigid3d& to_from_from, double reach) {
  std::vector<double> near;
  for (std::size_t i = 0; i < from.sample.size(); ++i) {
    if (wall[i] <= 0) continue;
    std::uint32_t j;
    float d2;
    if (to_break.NearestWithin((to_from_from * from.sample.positions[i].cast<double>()).cast<float>(),
                               float(reach * reach), &j, &d2))
      near.push_back(wall[i]);
  }
  return Median(near);
}


}  // namespace

double WallRatio(const AnalysedFragment& a, const std::vector<float>& wall_a, const KnnIndex& ia,
                 const AnalysedFragment& b, const std::vector<float>& wall_b, const KnnIndex& ib,
                 const Rigid3d& b_from_a) {
  if (ia.size() == 0 || ib.size() == 0) return 0;
  const double reach = 4 * std::max(a.spacing_mm, b.spacing_mm);
  const double ta = WallNear(a, wall_a, ib, b_from_a, reach), tb = WallNear(b, wall_b, ia, b_from_a.inverse(), reach);
  return std::max(ta, tb) > 0 ? std::min(ta, tb) / std::max(ta, tb) : 0;
}

bool IsThinShell(const ShellEstimate& e, double min_share) { return e.thickness > 0 && e.share >= min_share; }

namespace {

// Whether the point is at the shell's edge: seen along the skins' axis there, its
// neighbours leave a gap wider than `gap` radians round it (PCL's boundary test, in the
// mid-surface's tangent plane rather than a point's own: the strip's normals blend the
// skins' at any scale that spans the wall).
bool AtEdge(const PointCloud& c, const std::vector<std::uint32_t>& nb, std::size_t i, double gap, double min_offset) {
  Eigen::Matrix3d nn = Eigen::Matrix3d::Zero();
  for (auto j : nb) nn += c.normals[j].cast<double>() * c.normals[j].cast<double>().transpose();
  const Eigen::Vector3d axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(nn).eigenvectors().col(2);
  const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  std::vector<double> angle;
  for (auto j : nb) {
    const Eigen::Vector3d d = (c.positions[j] - c.positions[i]).cast<double>();
    if ((d - d.dot(axis) * axis).norm() > min_offset) angle.push_back(std::atan2(d.dot(e2), d.dot(e1)));
  }
  if (angle.size() < 3) return true;
  std::sort(angle.begin(), angle.end());
  double widest = angle.front() + 2 * M_PI - angle.back();
  for (std::size_t k = 1; k < angle.size(); ++k) widest = std::max(widest, angle[k] - angle[k - 1]);
  return widest > gap;
}

}  // namespace

void SegmentThinShell(AnalysedFragment* f, double thickness, const ShellSegmentOptions& o) {
  o.Check();
  const PointCloud& c = f->sample;
  const KnnIndex index(c.positions);
  const double s = f->spacing_mm;
  std::vector<std::uint8_t> label(c.size(), 0);
  tbb::parallel_for(std::size_t(0), c.size(), [&](std::size_t i) {
    std::vector<std::uint32_t> nb;
    std::vector<float> d2;
    index.Radius(c.positions[i], float(std::max(o.edge_radius * thickness, 3 * s)), &nb, &d2, false);
    label[i] = AtEdge(c, nb, i, o.edge_gap_deg * M_PI / 180, 0.5 * s);
  });
  Relabel(f, std::move(label));
}

}  // namespace sherd
