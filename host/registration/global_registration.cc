// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/global_registration.h"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <random>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"

namespace sherd {

void GlobalOptions::Check() const {
  SHERD_CHECK_INPUT(voxel_mm > 0 && feature_radius_mm > voxel_mm, "global registration: need 0 < voxel < feature radius");
  SHERD_CHECK_INPUT(inlier_mm > 0, "global registration: inlier distance must be positive");
  SHERD_CHECK_INPUT(edge_similarity > 0 && edge_similarity < 1, "global registration: edge similarity must be in (0, 1)");
  SHERD_CHECK_INPUT(max_iterations >= 1, "global registration: max iterations must be >= 1");
  SHERD_CHECK_INPUT(confidence > 0 && confidence < 1, "global registration: confidence must be in (0, 1)");
}

GlobalResult AlignGlobal(const PointCloud& source_full, const PointCloud& target_full, const GlobalOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(source_full.HasNormals() && target_full.HasNormals(), "global registration: both clouds need normals");
  const PointCloud source = SampleOnePerCell(source_full, o.voxel_mm), target = SampleOnePerCell(target_full, o.voxel_mm);
  GlobalResult r;
  r.source_points = long(source.size()), r.target_points = long(target.size());
  SHERD_CHECK_INPUT(source.size() >= 10 && target.size() >= 10, "global registration: too few points (", source.size(),
                    " and ", target.size(), " after sampling at ", o.voxel_mm, " mm)");
  const KnnIndex si(source.positions), ti(target.positions);
  const std::vector<Fpfh> fs = ComputeFpfh(source, si, o.feature_radius_mm), ft = ComputeFpfh(target, ti, o.feature_radius_mm);
  // Mutual nearest neighbours in feature space (OpenCV's brute-force matcher with cross-check).
  cv::Mat ms(int(fs.size()), 33, CV_32F, const_cast<float*>(fs[0].data()));
  cv::Mat mt(int(ft.size()), 33, CV_32F, const_cast<float*>(ft[0].data()));
  std::vector<cv::DMatch> dm;
  cv::BFMatcher(cv::NORM_L2, true).match(ms, mt, dm);
  r.matches = long(dm.size());
  if (dm.size() < 3) {  // nothing in common: an outcome, as when no motion is supported
    r.found = false;
    r.failure = Cat("global registration: only ", dm.size(), " feature matches");
    return r;
  }
  std::vector<Eigen::Vector3f> ps, pt;
  for (const auto& m : dm) ps.push_back(source.positions[std::size_t(m.queryIdx)]), pt.push_back(target.positions[std::size_t(m.trainIdx)]);

  const float inlier2 = float(o.inlier_mm * o.inlier_mm);
  auto count = [&](const Rigid3d& t) {
    long c = 0;
    const Eigen::Matrix3f rot = t.linear().cast<float>();
    const Eigen::Vector3f tr = t.translation().cast<float>();
    for (std::size_t k = 0; k < ps.size(); ++k) c += (rot * ps[k] + tr - pt[k]).squaredNorm() <= inlier2;
    return c;
  };
  std::mt19937 rng(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, ps.size() - 1);
  long best = 0;
  Rigid3d best_t = Rigid3d::Identity();
  long needed = o.max_iterations;
  const double min_edge = 2 * o.voxel_mm;
  for (r.iterations = 0; r.iterations < needed; ++r.iterations) {
    std::size_t k[3] = {pick(rng), pick(rng), pick(rng)};
    bool ok = k[0] != k[1] && k[1] != k[2] && k[0] != k[2];
    for (int a = 0; ok && a < 3; ++a) {
      const int b = (a + 1) % 3;
      const float ls = (ps[k[a]] - ps[k[b]]).norm(), lt = (pt[k[a]] - pt[k[b]]).norm();
      ok = ls >= min_edge && lt >= min_edge && std::min(ls, lt) >= o.edge_similarity * std::max(ls, lt);
    }
    if (!ok) continue;
    const Rigid3d t = FitRigid({ps[k[0]], ps[k[1]], ps[k[2]]}, {pt[k[0]], pt[k[1]], pt[k[2]]});
    const long c = count(t);
    if (c > best) {
      best = c, best_t = t;
      const double w = double(best) / double(ps.size());
      needed = std::min<long>(o.max_iterations, long(std::ceil(std::log(1 - o.confidence) / std::log(1 - w * w * w))));
    }
  }
  if (best < 3) {
    r.found = false;
    r.failure = Cat("global registration: no motion is supported by 3 of ", ps.size(), " feature matches");
    return r;
  }
  // Refit to every inlier, twice (the set can grow once the motion is better).
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Eigen::Vector3f> a, b;
    const Eigen::Matrix3f rot = best_t.linear().cast<float>();
    const Eigen::Vector3f tr = best_t.translation().cast<float>();
    for (std::size_t k = 0; k < ps.size(); ++k)
      if ((rot * ps[k] + tr - pt[k]).squaredNorm() <= inlier2) a.push_back(ps[k]), b.push_back(pt[k]);
    if (a.size() < 3) break;
    best_t = FitRigid(a, b);
  }
  r.target_from_source = best_t;
  r.inliers = count(best_t);
  long near = 0;
  for (const auto& p : source.positions) {
    float d2 = 0;
    ti.Nearest((best_t * p.cast<double>()).cast<float>(), &d2);
    near += d2 <= inlier2;
  }
  r.fitness = double(near) / double(source.size());
  return r;
}

}  // namespace sherd
