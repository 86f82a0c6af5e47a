// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/multiway_pairs.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"

namespace sherd::multiway {

namespace {

double Median(std::vector<float> d) {
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(d.size() / 2), d.end());
  return double(d[d.size() / 2]);
}

// The median distance of (at most 2000 of) the points from the plane of their 16 nearest.
double PlaneNoise(const PointCloud& c, const KnnIndex& index) {
  const std::size_t step = std::max<std::size_t>(1, c.size() / 2000);
  std::vector<float> d;
  std::vector<std::uint32_t> ids;
  std::vector<float> d2;
  for (std::size_t i = 0; i < c.size(); i += step) {
    index.Knn(c.positions[i], 16, &ids, &d2);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (auto k : ids) mean += c.positions[k].cast<double>();
    mean /= double(ids.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (auto k : ids) cov += (c.positions[k].cast<double>() - mean) * (c.positions[k].cast<double>() - mean).transpose();
    const Eigen::Vector3d n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
    d.push_back(float(std::abs(n.dot(c.positions[i].cast<double>() - mean))));
  }
  return Median(std::move(d));
}

void DeriveLengths(const ScanScale& s, const MultiwayOptions& o, Setup* setup) {
  GlobalOptions& g = setup->global;
  g.voxel_mm = o.voxel_mm > 0 ? o.voxel_mm : std::max(3 * s.spacing_mm, s.extent_mm / 70);
  g.feature_radius_mm = 5 * g.voxel_mm;
  g.inlier_mm = 1.5 * g.voxel_mm;
  g.max_iterations = 100000;
  g.hypotheses = o.hypotheses;
  g.seed = o.seed;
  setup->sample_mm = o.sample_mm > 0 ? o.sample_mm : std::max(2 * s.spacing_mm, s.extent_mm / 200);
  setup->kernel_mm = o.kernel_scale_mm > 0 ? o.kernel_scale_mm : s.spacing_mm;
  setup->spacing_mm = s.spacing_mm;
}

// The median point-to-plane distance of the sample's points within `reach` of a's.
double PlaneMedian(const ScanData& a, const PointCloud& sample, const Rigid3d& a_from_b, double reach) {
  const float r2 = float(reach * reach);
  std::vector<float> d;
  std::uint32_t id;
  float d2;
  for (const auto& p : sample.positions) {
    const Eigen::Vector3f q = (a_from_b * p.cast<double>()).cast<float>();
    if (a.index->NearestWithin(q, r2, &id, &d2)) d.push_back(std::abs(a.cloud->normals[id].dot(q - a.cloud->positions[id])));
  }
  return Median(std::move(d));
}

// From a pose near enough, ICP converges in 10-15 iterations; one that needs more than
// 25 is grinding on a motion that does not fit.
IcpOptions Stage(double reach, double kernel) {
  IcpOptions o;
  o.max_correspondence_mm = reach;
  o.kernel_scale_mm = kernel;
  o.max_iterations = 25;
  return o;
}

// Coarse ICP on the global samples (a few thousand points: cheap), each stage's kernel a
// third of its reach.
IcpResult Coarse(const Setup& s, int i, int j, Rigid3d i_from_j) {
  const GlobalFeatures &a = *s[i].features, &b = *s[j].features;
  IcpResult r;
  for (double reach : {2 * s.global.inlier_mm, s.global.inlier_mm}) {
    r = AlignPointToPlane(b.sample(), a.sample(), a.index(), i_from_j, Stage(reach, reach / 3));
    if (!r.ok()) return r;
    i_from_j = r.target_from_source;
  }
  return r;
}

// ICP of a scan's samples onto all of scan i's points in two stages, the second at the
// data's kernel scale: `first` moves in the first, `second` in the second. A motion that
// pairs less than `min_fitness` after the first goes no further.
IcpResult Fine(const Setup& s, int i, const Rigid3d& i_from_j, const PointCloud& first, const PointCloud& second,
               double min_fitness) {
  IcpResult r = AlignPointToPlane(first, *s[i].cloud, *s[i].index, i_from_j,
                                  Stage(s.global.voxel_mm / 2, s.global.voxel_mm / 6), s[i].rim.get());
  if (!r.ok() || r.fitness < min_fitness) return r;
  return AlignPointToPlane(second, *s[i].cloud, *s[i].index, r.target_from_source, Stage(s.reach(), s.kernel_mm),
                           s[i].rim.get());
}

void Measure(const Setup& s, const IcpResult& icp, bool mid, MultiwayEdge* e) {
  const ScanData &a = s[e->i], &b = s[e->j];
  e->i_from_j = icp.target_from_source;
  e->rmse_mm = icp.rmse_mm;
  e->overlap = std::max(icp.fitness, Share(b, a, e->i_from_j.inverse(), s.reach(), mid));
  e->plane_median_mm = PlaneMedian(a, mid ? b.mid : b.sample, e->i_from_j, s.reach());
}

}  // namespace

Setup Prepare(const std::vector<PointCloud>& scans, const MultiwayOptions& o, const ScanScale& scale) {
  Setup setup;
  DeriveLengths(scale, o, &setup);
  setup.scans.resize(scans.size());
  tbb::parallel_for(std::size_t(0), scans.size(), [&](std::size_t k) {
    auto d = std::make_unique<ScanData>();
    d->cloud = &scans[k];
    d->sample = SampleOnePerCell(scans[k], setup.sample_mm);
    d->mid = SampleOnePerCell(scans[k], std::max(setup.sample_mm, setup.global.voxel_mm / 2));
    d->index = std::make_unique<KnnIndex>(scans[k].positions);
    d->rim = std::make_unique<BoundaryTest>(scans[k], *d->index);
    d->features = std::make_unique<GlobalFeatures>(scans[k], setup.global);
    d->noise_mm = PlaneNoise(scans[k], *d->index);
    setup.scans[k] = std::move(d);
  });
  return setup;
}

double Share(const ScanData& a, const ScanData& b, const Rigid3d& a_from_b, double reach, bool mid) {
  const PointCloud& sample = mid ? b.mid : b.sample;
  const float r2 = float(reach * reach);
  long near = 0;
  std::uint32_t id;
  float d2;
  for (const auto& p : sample.positions)
    near += a.index->NearestWithin((a_from_b * p.cast<double>()).cast<float>(), r2, &id, &d2);
  return double(near) / double(std::max<std::size_t>(1, sample.size()));
}

bool Agrees(const Rigid3d& a, const Rigid3d& b, const Setup& s, const MultiwayOptions& o) {
  const Rigid3d d = a.inverse() * b;
  return RotationAngle(d) * 180 / M_PI <= o.loop_rotation_deg &&
         d.translation().norm() <= o.loop_translation_voxels * s.global.voxel_mm;
}

std::string Reject(const MultiwayEdge& e, const Setup& s, int n, const MultiwayOptions& o) {
  if (!e.dropped.empty()) return e.dropped;
  if (e.overlap < o.min_overlap)
    return Cat("overlap ", std::lround(100 * e.overlap), " % (at least ", std::lround(100 * o.min_overlap), " % needed)");
  // A true fit lies on the surface to within the scans' noise; a near miss of a similar
  // shape, or another object, lies off it by about a sample spacing.
  const double noise = std::max(s[e.i].noise_mm, s[e.j].noise_mm), bound = o.noise_factor * noise + 0.1 * s.spacing_mm;
  if (e.plane_median_mm > bound)
    return Cat("lies ", e.plane_median_mm, " mm off the other scan's surface (median; the scans' noise is ", noise,
               " mm, at most ", bound, " mm is taken)");
  if (o.turntable_deg > 0) {
    const double want = std::fmod(Steps(e.i, e.j, n) * o.turntable_deg, 360.0), got = RotationAngle(e.i_from_j) * 180 / M_PI;
    if (std::abs(std::min(want, 360 - want) - got) > o.turntable_tolerance_deg)
      return Cat("turns ", got, " deg, not the turntable's ", std::min(want, 360 - want), " deg");
  }
  return "";
}

MultiwayEdge RefineFrom(const Setup& s, int i, int j, const Rigid3d& i_from_j, const MultiwayOptions& o, bool mid) {
  MultiwayEdge e;
  e.i = i, e.j = j;
  const IcpResult icp = mid ? Fine(s, i, i_from_j, s[j].features->sample(), s[j].mid, o.min_overlap / 2)
                            : Fine(s, i, i_from_j, s[j].mid, s[j].sample, o.min_overlap / 2);
  if (!icp.ok()) {
    e.i_from_j = i_from_j;
    e.dropped = icp.failure;
    return e;
  }
  Measure(s, icp, mid, &e);
  e.dropped = Reject(e, s, int(s.scans.size()), o);
  return e;
}

std::vector<MultiwayEdge> PairHypotheses(const Setup& s, int i, int j, int pair, const MultiwayOptions& o) {
  if (!o.prior.empty() && o.prior[std::size_t(i)] && o.prior[std::size_t(j)]) {
    const Rigid3d start = o.prior[std::size_t(i)]->inverse() * *o.prior[std::size_t(j)];
    if (Share(s[i], s[j], start, 2 * s.global.inlier_mm, true) < o.min_overlap / 2) {
      MultiwayEdge apart;
      apart.i = i, apart.j = j, apart.i_from_j = start;
      apart.dropped = "the poses given keep them apart";
      return {apart};
    }
    const IcpResult coarse = Coarse(s, i, j, start);
    MultiwayEdge e = RefineFrom(s, i, j, coarse.ok() ? coarse.target_from_source : start, o, true);
    if (e.dropped.empty()) return {e};
  }
  GlobalOptions g = s.global;
  g.seed = o.seed + unsigned(pair);
  const GlobalResult gr = AlignGlobal(*s[j].features, *s[i].features, g);
  MultiwayEdge failed;  // the attempt that came closest, for the report
  failed.i = i, failed.j = j, failed.dropped = gr.found ? gr.failure : "no consensus of feature matches";
  double failed_overlap = -1;
  std::vector<MultiwayEdge> fits;
  std::vector<Rigid3d> refined;  // the coarse fits tried: RANSAC's runners-up often converge to one
  std::vector<Rigid3d> starts = {gr.target_from_source};
  starts.insert(starts.end(), gr.alternatives.begin(), gr.alternatives.end());
  for (std::size_t k = 0; gr.found && k < starts.size(); ++k) {
    const IcpResult coarse = Coarse(s, i, j, starts[k]);
    if (!coarse.ok()) {
      if (failed_overlap < 0) failed.dropped = coarse.failure;
      continue;
    }
    if (std::any_of(refined.begin(), refined.end(), [&](const Rigid3d& t) { return Agrees(t, coarse.target_from_source, s, o); }))
      continue;
    refined.push_back(coarse.target_from_source);
    // The coarse samples already tell a motion that pairs too little (their reach is wider
    // than the fine one, so a pair that overlaps enough pairs more here): no fine ICP for it.
    if (coarse.fitness < o.min_overlap) {
      if (coarse.fitness > failed_overlap) {
        failed.i_from_j = coarse.target_from_source, failed.overlap = coarse.fitness, failed_overlap = coarse.fitness;
        failed.dropped = Cat("overlap ", std::lround(100 * coarse.fitness), " % at the coarse scale (at least ",
                             std::lround(100 * o.min_overlap), " % needed)");
      }
      continue;
    }
    MultiwayEdge e = RefineFrom(s, i, j, coarse.target_from_source, o, true);
    e.global_inliers = k == 0 ? gr.inliers : 0;
    const bool seen = std::any_of(fits.begin(), fits.end(), [&](const MultiwayEdge& f) { return Agrees(f.i_from_j, e.i_from_j, s, o); });
    if (e.dropped.empty() && !seen) fits.push_back(e);
    if (!e.dropped.empty() && e.overlap > failed_overlap) failed = e, failed_overlap = e.overlap;
  }
  if (fits.empty()) return {failed};
  std::stable_sort(fits.begin(), fits.end(), [](const MultiwayEdge& a, const MultiwayEdge& b) { return a.overlap > b.overlap; });
  return fits;
}

}  // namespace sherd::multiway
