// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/multiview.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <memory>
#include <optional>

#include "common/base/error.h"
#include "common/filters/edge_points.h"
#include "common/geometry/cell_grid.h"

namespace sherd {

void MultiviewOptions::Check() const {
  SHERD_CHECK_INPUT(neighbours >= 1, "registration: neighbours must be >= 1");
  SHERD_CHECK_INPUT(sample_mm >= 0, "registration: sample size must be >= 0");
  SHERD_CHECK_INPUT(prior_rotation_sigma_deg > 0 && prior_translation_sigma_mm > 0,
                    "registration: prior sigmas must be positive");
  SHERD_CHECK_INPUT(min_fitness >= 0 && min_fitness < 1, "registration: min fitness must be in [0, 1)");
  for (double d : schedule_mm) SHERD_CHECK_INPUT(d > 0, "registration: schedule distances must be positive");
  icp.Check();
  graph.Check();
}

namespace {

// Of two alignments of one pair, the one whose pairs lie closer, unless they lie about as
// close: then the one that pairs more.
bool Better(const IcpResult& a, const IcpResult& b) {
  const double alike = 1.25;
  if (a.rmse_mm > alike * b.rmse_mm) return false;
  if (b.rmse_mm > alike * a.rmse_mm) return true;
  return a.fitness >= b.fitness;
}

// How far `b` moves the points of `cloud` from where `a` puts them, at most.
double Displacement(const Rigid3d& a, const Rigid3d& b, const PointCloud& cloud) {
  const Rigid3d a_from_b = a.inverse() * b;
  double d = 0;
  for (const auto& p : cloud.positions) d = std::max(d, (a_from_b * p.cast<double>() - p.cast<double>()).squaredNorm());
  return std::sqrt(d);
}

}  // namespace

MultiviewResult RegisterViews(const std::vector<PointCloud>& views, const std::vector<Rigid3d>& init,
                              const MultiviewOptions& o) {
  o.Check();
  const int n = int(views.size());
  SHERD_CHECK_INPUT(n >= 2, "registration needs at least two views, got ", n);
  SHERD_CHECK_INPUT(int(init.size()) == n, "registration: ", init.size(), " prior poses for ", n, " views");
  for (int k = 0; k < n; ++k) SHERD_CHECK_INPUT(views[k].size() >= 100, "view ", k, ": only ", views[k].size(), " points");
  for (int k = 0; k < n; ++k) SHERD_CHECK_INPUT(views[k].HasNormals(), "view ", k, ": no normals");

  std::vector<std::unique_ptr<KnnIndex>> index(views.size());
  std::vector<PointCloud> samples(views.size());
  std::vector<std::unique_ptr<BoundaryTest>> rim(views.size());
  tbb::parallel_for(0, n, [&](int k) {
    index[std::size_t(k)] = std::make_unique<KnnIndex>(views[k].positions);
    samples[std::size_t(k)] = SampleOnePerCell(views[k], o.sample_mm);
    rim[std::size_t(k)] = std::make_unique<BoundaryTest>(views[k], *index[std::size_t(k)]);
  });

  MultiviewResult result;
  const int reach = std::min(o.neighbours, n - 1);
  for (int i = 0; i < n; ++i)
    for (int d = 1; d <= reach; ++d) {
      const int j = (i + d) % n;
      if (n == 2 && i == 1) continue;  // two views: one edge
      MultiviewEdge e;
      e.i = i, e.j = j;
      result.edges.push_back(e);
    }
  // Each edge: ICP of view j's sample onto view i, from the prior's relative pose.
  const double final_mm = std::max(3 * o.icp.kernel_scale_mm, 0.5);
  tbb::parallel_for(std::size_t(0), result.edges.size(), [&](std::size_t k) {
    MultiviewEdge& e = result.edges[k];
    const Rigid3d prior = init[std::size_t(e.i)].inverse() * init[std::size_t(e.j)];
    // Empty where a stage found too few pairs.
    auto align = [&](std::size_t first_stage) -> std::optional<IcpResult> {
      Rigid3d t = prior;
      IcpResult r;
      for (std::size_t s = first_stage; s <= o.schedule_mm.size(); ++s) {
        IcpOptions stage = o.icp;
        stage.prior_rotation_sigma_deg = o.prior_rotation_sigma_deg;
        stage.prior_translation_sigma_mm = o.prior_translation_sigma_mm;
        if (s < o.schedule_mm.size()) {
          stage.max_correspondence_mm = o.schedule_mm[s];
          stage.kernel_scale_mm = o.schedule_mm[s] / 3;
          stage.convergence_mm = std::max(o.icp.convergence_mm, 1e-3);
        } else {
          stage.max_correspondence_mm = final_mm;
        }
        r = AlignPointToPlane(samples[std::size_t(e.j)], views[std::size_t(e.i)], *index[std::size_t(e.i)], t, stage,
                              rim[std::size_t(e.i)].get());
        if (!r.ok()) return std::nullopt;
        t = r.target_from_source;
      }
      return r;
    };
    const std::optional<IcpResult> wide = align(0);
    std::optional<IcpResult> fine;
    // From a good prior, the wide first stage can slide a thin wall or a flat break along
    // itself into a pose that pairs more and is wrong; the fine stages alone, from the
    // prior, keep to the right one. Where the wide stage barely moved, they would end
    // where it did.
    if (o.schedule_mm.size() > 1 &&
        (!wide || Displacement(prior, wide->target_from_source, samples[std::size_t(e.j)]) > final_mm / 2))
      fine = align(1);
    if (!wide && !fine) return;  // too little overlap from the prior: the edge stays unused
    const IcpResult& r = !fine ? *wide : !wide ? *fine : Better(*wide, *fine) ? *wide : *fine;
    e.i_from_j = r.target_from_source;
    e.fitness = r.fitness;
    e.rmse_mm = r.rmse_mm;
    e.iterations = r.iterations;
    e.used = r.fitness >= o.min_fitness;
  });

  std::vector<PoseGraphEdge> graph;
  for (const auto& e : result.edges) {
    if (!e.used) continue;
    PoseGraphEdge g;
    g.i = e.i, g.j = e.j, g.i_from_j = e.i_from_j;
    // The last stage's normal equations at the solution: how well the overlap pins each
    // direction of motion (a surface of revolution barely pins the turn about its axis).
    g.information = IcpInformation(samples[std::size_t(e.j)], views[std::size_t(e.i)], *index[std::size_t(e.i)],
                                   e.i_from_j, final_mm, o.icp, rim[std::size_t(e.i)].get());
    graph.push_back(g);
  }
  result.object_from_camera = init;
  PoseGraphOptions go = o.graph;
  go.fixed_node = 0;
  result.graph = OptimisePoseGraph(&result.object_from_camera, graph, go);
  return result;
}

}  // namespace sherd
