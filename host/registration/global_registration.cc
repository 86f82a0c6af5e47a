// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/global_registration.h"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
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
  SHERD_CHECK_INPUT(hypotheses >= 1 && min_iterations >= 0, "global registration: hypotheses must be >= 1");
}

namespace {

// The feature matches' positions, source and target.
struct Matches {
  std::vector<Eigen::Vector3f> source, target;
  float inlier2;
  long Count(const Rigid3d& t) const {
    long c = 0;
    const Eigen::Matrix3f rot = t.linear().cast<float>();
    const Eigen::Vector3f tr = t.translation().cast<float>();
    for (std::size_t k = 0; k < source.size(); ++k) c += (rot * source[k] + tr - target[k]).squaredNorm() <= inlier2;
    return c;
  }
};

struct Consensus {
  long count = 0;
  Rigid3d t = Rigid3d::Identity();
};

// Keeps the `keep` best distinct motions, best first: one within 10 degrees and two
// inlier distances of a kept one is the same motion, and replaces it only if better.
void Keep(std::vector<Consensus>* top, const Consensus& c, std::size_t keep, double near_mm) {
  for (auto it = top->begin(); it != top->end(); ++it) {
    const Rigid3d d = it->t.inverse() * c.t;
    if (RotationAngle(d) < 10 * M_PI / 180 && d.translation().norm() < near_mm) {
      if (c.count <= it->count) return;
      top->erase(it);
      break;
    }
  }
  auto at = std::find_if(top->begin(), top->end(), [&](const Consensus& k) { return k.count < c.count; });
  top->insert(at, c);
  if (top->size() > keep) top->pop_back();
}

// A sample of three matches whose edges are long enough and agree in length.
bool Plausible(const Matches& m, const std::size_t k[3], const GlobalOptions& o) {
  if (k[0] == k[1] || k[1] == k[2] || k[0] == k[2]) return false;
  const double min_edge = 2 * o.voxel_mm;
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3;
    const float ls = (m.source[k[a]] - m.source[k[b]]).norm(), lt = (m.target[k[a]] - m.target[k[b]]).norm();
    if (ls < min_edge || lt < min_edge || std::min(ls, lt) < o.edge_similarity * std::max(ls, lt)) return false;
  }
  return true;
}

// RANSAC over minimal samples, stopping once the best consensus is found with the
// confidence asked (and not before min_iterations when runners-up are wanted).
std::vector<Consensus> Sample(const Matches& m, const GlobalOptions& o, int* iterations) {
  std::mt19937 rng(o.seed);
  std::uniform_int_distribution<std::size_t> pick(0, m.source.size() - 1);
  std::vector<Consensus> top;
  long needed = o.max_iterations;
  const long at_least = o.hypotheses > 1 ? std::min(o.min_iterations, o.max_iterations) : 0;
  for (*iterations = 0; *iterations < std::max(needed, at_least); ++*iterations) {
    const std::size_t k[3] = {pick(rng), pick(rng), pick(rng)};
    if (!Plausible(m, k, o)) continue;
    const Rigid3d t = FitRigid({m.source[k[0]], m.source[k[1]], m.source[k[2]]}, {m.target[k[0]], m.target[k[1]], m.target[k[2]]});
    const long c = m.Count(t);
    const long best = top.empty() ? 0 : top[0].count;
    if (c > best || (o.hypotheses > 1 && c >= 3 && (top.size() < std::size_t(o.hypotheses) || c > top.back().count)))
      Keep(&top, {c, t}, std::size_t(o.hypotheses), 2 * o.inlier_mm);
    if (c > best) {
      const double w = double(c) / double(m.source.size());
      needed = std::min<long>(o.max_iterations, long(std::ceil(std::log(1 - o.confidence) / std::log(1 - w * w * w))));
    }
  }
  return top;
}

// Refit to every inlier, twice (the set can grow once the motion is better).
Rigid3d Refit(const Matches& m, Rigid3d t) {
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Eigen::Vector3f> a, b;
    const Eigen::Matrix3f rot = t.linear().cast<float>();
    const Eigen::Vector3f tr = t.translation().cast<float>();
    for (std::size_t k = 0; k < m.source.size(); ++k)
      if ((rot * m.source[k] + tr - m.target[k]).squaredNorm() <= m.inlier2) a.push_back(m.source[k]), b.push_back(m.target[k]);
    if (a.size() < 3) break;
    t = FitRigid(a, b);
  }
  return t;
}

}  // namespace

GlobalFeatures::GlobalFeatures(const PointCloud& cloud, const GlobalOptions& o) : voxel_mm_(o.voxel_mm) {
  o.Check();
  SHERD_CHECK_INPUT(cloud.HasNormals(), "global registration: both clouds need normals");
  sample_ = SampleOnePerCell(cloud, o.voxel_mm);
  SHERD_CHECK_INPUT(sample_.size() >= 10, "global registration: too few points (", sample_.size(), " after sampling at ",
                    o.voxel_mm, " mm)");
  index_ = std::make_unique<KnnIndex>(sample_.positions);
  features_ = ComputeFpfh(sample_, *index_, o.feature_radius_mm);
}

GlobalFeatures::~GlobalFeatures() = default;

GlobalResult AlignGlobal(const PointCloud& source_full, const PointCloud& target_full, const GlobalOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(source_full.HasNormals() && target_full.HasNormals(), "global registration: both clouds need normals");
  const GlobalFeatures source(source_full, o), target(target_full, o);
  return AlignGlobal(source, target, o);
}

GlobalResult AlignGlobal(const GlobalFeatures& gs, const GlobalFeatures& gt, const GlobalOptions& o) {
  o.Check();
  const PointCloud &source = gs.sample(), &target = gt.sample();
  const KnnIndex& ti = gt.index();
  const std::vector<Fpfh>&fs = gs.features(), &ft = gt.features();
  GlobalResult r;
  r.source_points = long(source.size()), r.target_points = long(target.size());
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

  const Matches m{std::move(ps), std::move(pt), float(o.inlier_mm * o.inlier_mm)};
  std::vector<Consensus> top = Sample(m, o, &r.iterations);
  if (top.empty() || top[0].count < 3) {
    r.found = false;
    r.failure = Cat("global registration: no motion is supported by 3 of ", m.source.size(), " feature matches");
    return r;
  }
  const Rigid3d best_t = Refit(m, top[0].t);
  for (std::size_t k = 1; k < top.size(); ++k) r.alternatives.push_back(Refit(m, top[k].t));
  r.target_from_source = best_t;
  r.inliers = m.Count(best_t);
  long near = 0;
  for (const auto& p : source.positions) {
    float d2 = 0;
    ti.Nearest((best_t * p.cast<double>()).cast<float>(), &d2);
    near += d2 <= m.inlier2;
  }
  r.fitness = double(near) / double(source.size());
  return r;
}

}  // namespace sherd
