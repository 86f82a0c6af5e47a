// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/multiway.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/base/error.h"
#include "host/meshing/poisson_mesh.h"
#include "host/registration/multiway_pairs.h"

namespace sherd {

using multiway::Setup;

void MultiwayOptions::Check() const {
  SHERD_CHECK_INPUT(voxel_mm >= 0 && sample_mm >= 0 && kernel_scale_mm >= 0,
                    "multiway registration: cell sizes and kernel scale must be >= 0 (0: from the data)");
  SHERD_CHECK_INPUT(min_overlap > 0 && min_overlap < 1, "multiway registration: min overlap must be in (0, 1)");
  SHERD_CHECK_INPUT(hypotheses >= 1, "multiway registration: hypotheses must be >= 1");
  SHERD_CHECK_INPUT(noise_factor > 0, "multiway registration: noise factor must be positive");
  SHERD_CHECK_INPUT(loop_rotation_deg > 0 && loop_translation_voxels > 0,
                    "multiway registration: loop tolerances must be positive");
  SHERD_CHECK_INPUT(refine_rounds >= 0, "multiway registration: refine rounds must be >= 0");
  SHERD_CHECK_INPUT(turntable_deg >= 0 && turntable_deg < 180, "multiway registration: turntable step must be in [0, 180)");
  SHERD_CHECK_INPUT(turntable_tolerance_deg > 0, "multiway registration: turntable tolerance must be positive");
  graph.Check();
}

ScanScale MeasureScale(const PointCloud& scan) {
  const KnnIndex index(scan.positions);
  const BoundingBox b = scan.Bounds();
  return {MedianSpacing(scan, index), double((b.max - b.min).norm())};
}

ScanScale MeasureScale(const std::vector<PointCloud>& scans) {
  SHERD_CHECK_INPUT(!scans.empty(), "scan scale: no scans");
  std::vector<double> spacing(scans.size()), extent(scans.size());
  tbb::parallel_for(std::size_t(0), scans.size(), [&](std::size_t k) {
    const ScanScale s = MeasureScale(scans[k]);
    spacing[k] = s.spacing_mm, extent[k] = s.extent_mm;
  });
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  return {median(spacing), median(extent)};
}

namespace {

std::vector<std::pair<int, int>> PairsToTry(int n, const MultiwayOptions& o) {
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (o.turntable_deg == 0 || multiway::Steps(i, j, n) <= 2) pairs.emplace_back(i, j);
  return pairs;
}

// --- placing the scans ---

// Every pair's motions that fit, as one list, and per scan the ones that touch it.
struct Motions {
  std::vector<MultiwayEdge> all;
  std::vector<std::vector<int>> at;  // per scan: indices into all
};

Motions Collect(const std::vector<std::vector<MultiwayEdge>>& per_pair, int n) {
  Motions m;
  m.at.resize(std::size_t(n));
  for (const auto& fits : per_pair)
    for (const auto& e : fits)
      if (e.dropped.empty()) {
        m.at[std::size_t(e.i)].push_back(int(m.all.size()));
        m.at[std::size_t(e.j)].push_back(int(m.all.size()));
        m.all.push_back(e);
      }
  return m;
}

struct Placement {
  std::vector<bool> placed;
  std::vector<Rigid3d> pose;  // start_from_scan
  double score = 0;           // the overlaps of the motions that agree with the poses
  int count = 0;
};

// Where motion e puts scan `to` given the pose of the scan at its other end.
Rigid3d Across(const MultiwayEdge& e, int to, const Rigid3d& other) {
  return to == e.j ? other * e.i_from_j : other * e.i_from_j.inverse();
}

// How well scan k at `pose` agrees with the scans placed: the overlaps of its motions
// to them that agree with their poses.
double Support(const Motions& m, const Placement& p, int k, const Rigid3d& pose, const Setup& s, const MultiwayOptions& o) {
  double support = 0;
  for (int h : m.at[std::size_t(k)]) {
    const MultiwayEdge& e = m.all[std::size_t(h)];
    const int q = e.i == k ? e.j : e.i;
    if (p.placed[std::size_t(q)] && multiway::Agrees(Across(e, k, p.pose[std::size_t(q)]), pose, s, o)) support += e.overlap;
  }
  return support;
}

// From one motion, the scans placed greedily: next, the scan and motion that agree with
// the most of what is placed.
Placement Grow(const Motions& m, int start, int n, const Setup& s, const MultiwayOptions& o) {
  Placement p;
  p.placed.assign(std::size_t(n), false);
  p.pose.assign(std::size_t(n), Rigid3d::Identity());
  const MultiwayEdge& first = m.all[std::size_t(start)];
  p.placed[std::size_t(first.i)] = p.placed[std::size_t(first.j)] = true;
  p.pose[std::size_t(first.j)] = first.i_from_j;
  p.score = first.overlap, p.count = 2;
  for (;;) {
    double best = 0;
    int best_scan = -1;
    Rigid3d best_pose;
    for (const auto& e : m.all) {
      if (p.placed[std::size_t(e.i)] == p.placed[std::size_t(e.j)]) continue;
      const int k = p.placed[std::size_t(e.i)] ? e.j : e.i, q = k == e.j ? e.i : e.j;
      const Rigid3d pose = Across(e, k, p.pose[std::size_t(q)]);
      const double support = Support(m, p, k, pose, s, o);
      if (support > best) best = support, best_scan = k, best_pose = pose;
    }
    if (best_scan < 0) return p;
    p.placed[std::size_t(best_scan)] = true;
    p.pose[std::size_t(best_scan)] = best_pose;
    p.score += best, ++p.count;
  }
}

// The best placement over the starting motions (the most scans, then the most agreement).
// Each growth costs about 2 H^2 agreement tests for H motions, so many scans start from the
// 4 n motions that overlap most, not from all of them.
Placement Place(const Motions& m, int n, const Setup& s, const MultiwayOptions& o) {
  std::vector<int> starts(m.all.size());
  for (std::size_t k = 0; k < starts.size(); ++k) starts[k] = int(k);
  std::stable_sort(starts.begin(), starts.end(),
                   [&](int a, int b) { return m.all[std::size_t(a)].overlap > m.all[std::size_t(b)].overlap; });
  starts.resize(std::min(starts.size(), std::size_t(4 * n)));
  std::vector<Placement> tries(starts.size());
  tbb::parallel_for(std::size_t(0), starts.size(), [&](std::size_t k) { tries[k] = Grow(m, starts[k], n, s, o); });
  Placement best;
  best.placed.assign(std::size_t(n), false);
  best.pose.assign(std::size_t(n), Rigid3d::Identity());
  for (auto& t : tries)
    if (t.count > best.count || (t.count == best.count && t.score > best.score)) best = std::move(t);
  return best;
}

// Per pair, the motion the poses agree with (used), or the best one and why it is not used.
std::vector<MultiwayEdge> ChooseEdges(const std::vector<std::vector<MultiwayEdge>>& per_pair, const Placement& p,
                                      const Setup& s, const MultiwayOptions& o) {
  std::vector<MultiwayEdge> edges;
  for (const auto& fits : per_pair) {
    MultiwayEdge chosen = fits.front();
    const bool both = p.placed[std::size_t(chosen.i)] && p.placed[std::size_t(chosen.j)];
    for (const auto& e : fits)
      if (e.dropped.empty() && both &&
          multiway::Agrees(p.pose[std::size_t(e.i)].inverse() * p.pose[std::size_t(e.j)], e.i_from_j, s, o)) {
        chosen = e;
        chosen.used = true;
        break;
      }
    if (!chosen.used && chosen.dropped.empty())
      chosen.dropped = both ? "its motions disagree with the poses the other pairs give"
                            : "joins a scan outside the main group";
    edges.push_back(chosen);
  }
  return edges;
}

// --- the pose graph ---

Matrix6d Information(const Setup& s, const MultiwayEdge& e) {
  IcpOptions icp;
  icp.kernel_scale_mm = s.kernel_mm;
  return IcpInformation(s[e.j].sample, *s[e.i].cloud, *s[e.i].index, e.i_from_j, s.reach(), icp, s[e.i].rim.get());
}

// Optimises the placed scans' poses over the used edges; the reference keeps its pose.
PoseGraphReport Optimise(const Setup& s, const std::vector<MultiwayEdge>& edges, const std::vector<bool>& placed,
                         int reference, const PoseGraphOptions& options, std::vector<Rigid3d>* poses) {
  std::vector<int> node(placed.size(), -1);
  std::vector<Rigid3d> x;
  for (std::size_t a = 0; a < placed.size(); ++a)
    if (placed[a]) node[a] = int(x.size()), x.push_back((*poses)[a]);
  std::vector<const MultiwayEdge*> used;
  for (const auto& e : edges)
    if (e.used) used.push_back(&e);
  std::vector<PoseGraphEdge> g(used.size());
  tbb::parallel_for(std::size_t(0), used.size(), [&](std::size_t k) {
    const MultiwayEdge& e = *used[k];
    g[k] = {node[std::size_t(e.i)], node[std::size_t(e.j)], e.i_from_j, Information(s, e)};
  });
  PoseGraphOptions o = options;
  o.fixed_node = node[std::size_t(reference)];
  const PoseGraphReport r = OptimisePoseGraph(&x, g, o);
  for (std::size_t a = 0; a < placed.size(); ++a)
    if (placed[a]) (*poses)[a] = x[std::size_t(node[a])];
  return r;
}

// One round from the poses found: every pair of placed scans that overlaps there is
// refined by fine ICP from where the poses put it, and used when it fits and agrees.
void RefineEdges(const Setup& s, const MultiwayOptions& o, const std::vector<bool>& placed,
                 const std::vector<Rigid3d>& poses, std::vector<MultiwayEdge>* edges) {
  tbb::parallel_for(std::size_t(0), edges->size(), [&](std::size_t k) {
    MultiwayEdge& e = (*edges)[k];
    if (!placed[std::size_t(e.i)] || !placed[std::size_t(e.j)]) return;
    const Rigid3d predicted = poses[std::size_t(e.i)].inverse() * poses[std::size_t(e.j)];
    if (!e.used && multiway::Share(s[e.i], s[e.j], predicted, s.global.voxel_mm) < o.min_overlap) return;
    MultiwayEdge r = multiway::RefineFrom(s, e.i, e.j, predicted, o);
    if (r.dropped.empty() && !multiway::Agrees(predicted, r.i_from_j, s, o))
      r.dropped = "disagrees with the poses the other pairs give";
    r.used = r.dropped.empty();
    r.global_inliers = e.global_inliers;
    if (r.used || e.used) e = r;
  });
}

std::string WhyNotPlaced(int a, const std::vector<MultiwayEdge>& edges, const std::vector<bool>& placed) {
  const MultiwayEdge* best = nullptr;
  for (const auto& e : edges)
    if ((e.i == a || e.j == a) && (!best || e.overlap > best->overlap)) best = &e;
  if (!best) return "no pair with it was tried";
  const int other = best->i == a ? best->j : best->i;
  if (best->dropped == "joins a scan outside the main group" && !placed[std::size_t(other)])
    return Cat("fits scan ", other, " (", std::lround(100 * best->overlap), " %), but neither fits the main group");
  return Cat("overlaps no other scan: its best pair, with scan ", other, ", ", best->dropped);
}

}  // namespace

MultiwayResult RegisterMultiway(const std::vector<PointCloud>& scans, const MultiwayOptions& o) {
  o.Check();
  const auto t0 = std::chrono::steady_clock::now();
  const int n = int(scans.size());
  SHERD_CHECK_INPUT(n >= 2, "multiway registration: ", n, " scans; it needs at least two");
  SHERD_CHECK_INPUT(o.prior.empty() || o.prior.size() == scans.size(), "multiway registration: ", o.prior.size(),
                    " prior poses for ", n, " scans");
  for (int k = 0; k < n; ++k) {
    const PointCloud& c = scans[std::size_t(k)];
    SHERD_CHECK_INPUT(c.HasNormals() && c.size() >= 20, "multiway registration: scan ", k, " has ", c.size(), " points",
                      c.HasNormals() ? "" : " and no normals");
  }
  MultiwayResult r;
  r.scale = MeasureScale(scans);
  const Setup s = multiway::Prepare(scans, o, r.scale);
  r.global = s.global, r.sample_mm = s.sample_mm, r.kernel_scale_mm = s.kernel_mm;

  const auto pairs = PairsToTry(n, o);
  r.pairs_tried = int(pairs.size());
  std::vector<std::vector<MultiwayEdge>> per_pair(pairs.size());
  tbb::parallel_for(std::size_t(0), pairs.size(), [&](std::size_t k) {
    per_pair[k] = multiway::PairHypotheses(s, pairs[k].first, pairs[k].second, int(k), o);
  });
  const Motions motions = Collect(per_pair, n);
  Placement p = Place(motions, n, s, o);
  r.placed = p.placed;
  r.reference = int(std::find(p.placed.begin(), p.placed.end(), true) - p.placed.begin());
  if (r.reference == n) r.reference = -1;
  r.edges = ChooseEdges(per_pair, p, s, o);
  r.model_from_scan.assign(std::size_t(n), Rigid3d::Identity());
  if (r.reference >= 0) {
    for (int a = 0; a < n; ++a) r.model_from_scan[std::size_t(a)] = p.pose[std::size_t(r.reference)].inverse() * p.pose[std::size_t(a)];
    for (int round = 0; round <= o.refine_rounds; ++round) {
      if (round > 0) RefineEdges(s, o, r.placed, r.model_from_scan, &r.edges);
      r.graph = Optimise(s, r.edges, r.placed, r.reference, o.graph, &r.model_from_scan);
        }
  }
  r.why_not.assign(std::size_t(n), "");
  for (int a = 0; a < n; ++a)
    if (!r.placed[std::size_t(a)]) r.why_not[std::size_t(a)] = WhyNotPlaced(a, r.edges, r.placed);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace sherd
