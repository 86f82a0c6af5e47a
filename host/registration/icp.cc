// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/registration/icp.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "common/base/error.h"
#include "common/filters/edge_points.h"

namespace sherd {

void IcpOptions::Check() const {
  SHERD_CHECK_INPUT(max_iterations >= 1, "ICP: max iterations must be >= 1");
  SHERD_CHECK_INPUT(max_correspondence_mm > 0, "ICP: max correspondence distance must be positive");
  SHERD_CHECK_INPUT(kernel_scale_mm > 0, "ICP: kernel scale must be positive");
  SHERD_CHECK_INPUT(convergence_mm > 0, "ICP: convergence threshold must be positive");
  SHERD_CHECK_INPUT(prior_rotation_sigma_deg >= 0 && prior_translation_sigma_mm >= 0,
                    "ICP: prior sigmas must be >= 0");
  SHERD_CHECK_INPUT((prior_rotation_sigma_deg > 0) == (prior_translation_sigma_mm > 0),
                    "ICP: give both prior sigmas or neither");
  SHERD_CHECK_INPUT(max_normal_angle_deg > 0 && max_normal_angle_deg <= 180, "ICP: max normal angle must be in (0, 180]");
  SHERD_CHECK_INPUT(coarse_stride >= 1, "ICP: coarse stride must be >= 1");
}

namespace {

double Weight(RobustKernel kernel, double r, double scale) {
  const double a = std::abs(r);
  switch (kernel) {
    case RobustKernel::kL2: return 1;
    case RobustKernel::kHuber: return a <= scale ? 1 : scale / a;
    case RobustKernel::kTukey: {
      if (a >= scale) return 0;
      const double u = 1 - (a / scale) * (a / scale);
      return u * u;
    }
  }
  return 1;
}

// The normal equations of one iteration: sum of w J^T J and w J^T r over the pairs.
struct System {
  Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> jtr = Eigen::Matrix<double, 6, 1>::Zero();
  long pairs = 0;
  double sq_sum = 0;  // point-to-point squared distances of the pairs
  void Add(const System& o) {
    jtj += o.jtj;
    jtr += o.jtr;
    pairs += o.pairs;
    sq_sum += o.sq_sum;
  }
};

// The low 10 bits of x, two zero bits after each (one coordinate of a Morton code).
std::uint64_t Spread10(std::uint64_t x) {
  x &= 0x3FF;
  x = (x | x << 16) & 0x30000FF;
  x = (x | x << 8) & 0x300F00F;
  x = (x | x << 4) & 0x30C30C3;
  x = (x | x << 2) & 0x9249249;
  return x;
}

// The points' indices along a Z-order curve of 1024 cells a side: fine enough for the
// cache, and the 30-bit code and a 32-bit index sort as one 64-bit integer.
std::vector<std::uint32_t> MortonOrder(const std::vector<Eigen::Vector3f>& p) {
  if (p.empty()) return {};
  Eigen::Vector3f lo = p[0], hi = p[0];
  for (const auto& q : p) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
  const float scale = 1023.0f / std::max(1e-12f, (hi - lo).maxCoeff());
  std::vector<std::uint64_t> keyed(p.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, p.size(), 8192), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const Eigen::Vector3f c = (p[i] - lo) * scale;
      const std::uint64_t code =
          Spread10(std::uint64_t(c.x())) | Spread10(std::uint64_t(c.y())) << 1 | Spread10(std::uint64_t(c.z())) << 2;
      keyed[i] = code << 32 | i;
    }
  });
  tbb::parallel_sort(keyed.begin(), keyed.end());
  std::vector<std::uint32_t> order(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) order[i] = std::uint32_t(keyed[i]);
  return order;
}

// The positions and normals in Z order: queries in this order descend the same part of
// the tree one after another, so its nodes and points stay in cache whatever order the
// input came in (on a million-point pair, a third of the search time).
PointCloud InZOrder(const PointCloud& c) {
  PointCloud out;
  const std::vector<std::uint32_t> order = MortonOrder(c.positions);
  out.positions.resize(c.size());
  if (c.HasNormals()) out.normals.resize(c.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    out.positions[k] = c.positions[order[k]];
    if (c.HasNormals()) out.normals[k] = c.normals[order[k]];
  }
  return out;
}

constexpr std::uint32_t kNoPair = std::numeric_limits<std::uint32_t>::max();

// `last_pair`, if given, holds each source point's target from the previous pass (kNoPair
// for none) and receives this pass's. The old pair's distance bounds the new search from
// the start — the nearest point is no farther than the last one — which spares most of
// the k-d tree's backtracking; the answer is the same.
System Linearise(const PointCloud& source, const PointCloud& target, const KnnIndex& index, const Rigid3d& t,
                 const IcpOptions& o, const BoundaryTest* skip,
                 std::vector<std::uint32_t>* last_pair = nullptr) {
  // Pairs at exactly the maximum distance count, as they always have.
  const float max_d2 = std::nextafter(float(o.max_correspondence_mm * o.max_correspondence_mm), INFINITY);
  const bool check_normals = source.HasNormals() && o.max_normal_angle_deg < 180;
  const double min_cos = std::cos(o.max_normal_angle_deg * M_PI / 180);
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, source.size(), 2048), System{},
      [&](const tbb::blocked_range<std::size_t>& r, System s) {
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
          const Eigen::Vector3d p = t * source.positions[i].cast<double>();
          const Eigen::Vector3f pf = p.cast<float>();
          float bound = max_d2;
          // (Loosened a little: the tree sums the squares in its own order.)
          if (last_pair && (*last_pair)[i] != kNoPair)
            bound = std::min(bound, (target.positions[(*last_pair)[i]] - pf).squaredNorm() * (1 + 1e-5f) + 1e-12f);
          float d2 = 0;
          std::uint32_t j = 0;
          bool found = index.NearestWithin(pf, bound, &j, &d2);
          if (!found && bound < max_d2) found = index.NearestWithin(pf, max_d2, &j, &d2);
          if (last_pair) (*last_pair)[i] = found ? j : kNoPair;
          if (!found || (skip && (*skip)(j))) continue;
          const Eigen::Vector3d q = target.positions[j].cast<double>();
          const Eigen::Vector3d n = target.normals[j].cast<double>();
          if (check_normals && std::abs((t.linear() * source.normals[i].cast<double>()).dot(n)) < min_cos) continue;
          const double res = n.dot(p - q);
          const double w = Weight(o.kernel, res, o.kernel_scale_mm);
          ++s.pairs;
          s.sq_sum += (p - q).squaredNorm();
          if (w == 0) continue;
          Eigen::Matrix<double, 6, 1> jac;
          jac.head<3>() = p.cross(n);  // d res / d rotation (left-multiplied small rotation)
          jac.tail<3>() = n;
          s.jtj.noalias() += w * jac * jac.transpose();
          s.jtr.noalias() += w * res * jac;
        }
        return s;
      },
      [](System a, const System& b) {
        a.Add(b);
        return a;
      });
}

// The prior's normal equations at pose t, in the left-perturbation parameters about the
// origin. Its residual is the motion from init, expressed about centre c, where a
// rotation does not also carry the object around a far-off origin: xi = M xi_c with
// M = [I 0; [c]x I] (v = v_c + c x w), so the prior's information is M^-T L M^-1.
void AddPrior(const Rigid3d& t, const Rigid3d& init, const Eigen::Vector3d& c, const IcpOptions& o,
              Eigen::Matrix<double, 6, 6>* a, Eigen::Matrix<double, 6, 1>* b) {
  Rigid3d to_c = Rigid3d::Identity();
  to_c.translation() = -c;
  const Rigid3d d = to_c * t * init.inverse() * to_c.inverse();
  const Vector6d delta = LogRigid(d);
  Eigen::Matrix<double, 6, 6> m_inv = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix3d cx;
  cx << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0;
  m_inv.block<3, 3>(3, 0) = -cx;
  const double sr = o.prior_rotation_sigma_deg * M_PI / 180, st = o.prior_translation_sigma_mm;
  const double scale = o.kernel_scale_mm * o.kernel_scale_mm;
  Eigen::Matrix<double, 6, 1> info;
  info << Eigen::Vector3d::Constant(scale / (sr * sr)), Eigen::Vector3d::Constant(scale / (st * st));
  const Eigen::Matrix<double, 6, 6> l = info.asDiagonal();
  *a += m_inv.transpose() * l * m_inv;
  *b += m_inv.transpose() * l * delta;
}

// Every `stride`-th point of a cloud (positions and normals).
PointCloud EveryNth(const PointCloud& c, int stride) {
  PointCloud out;
  for (std::size_t i = 0; i < c.size(); i += std::size_t(stride)) {
    out.positions.push_back(c.positions[i]);
    if (c.HasNormals()) out.normals.push_back(c.normals[i]);
  }
  return out;
}

// What one run of iterations needs besides the clouds.
struct IcpProblem {
  const PointCloud& target;
  const KnnIndex& index;
  const Rigid3d& init;
  const IcpOptions& o;
  const BoundaryTest* skip;
  Eigen::Vector3d centre;  // the prior's, when there is one
};

// Gauss-Newton iterations from r->target_from_source until an update moves less than
// `converge_mm` (or stalls under ten times it) or `iterations` have run; r->iterations
// counts on. Returns the last pass's
// pairs (valid as the final ones only when r->converged), or stops with too_few_pairs.
System Iterate(const IcpProblem& p, const PointCloud& source, int iterations, double converge_mm,
               std::vector<std::uint32_t>* pairs, IcpResult* r) {
  System last;
  r->converged = false;
  double previous_step = INFINITY;
  for (int it = 0; it < iterations; ++it) {
    ++r->iterations;
    last = Linearise(source, p.target, p.index, r->target_from_source, p.o, p.skip, pairs);
    if (last.pairs < 6) {
      r->too_few_pairs = true;
      r->failure = Cat("ICP: only ", last.pairs, " point pairs within ", p.o.max_correspondence_mm,
                       " mm; the initial pose is too far off");
      return last;
    }
    // A tiny damping keeps degenerate geometry (a plane slides along itself) solvable.
    Eigen::Matrix<double, 6, 6> a = last.jtj + 1e-9 * last.jtj.trace() * Eigen::Matrix<double, 6, 6>::Identity();
    Eigen::Matrix<double, 6, 1> b = last.jtr;
    if (p.o.prior_rotation_sigma_deg > 0) AddPrior(r->target_from_source, p.init, p.centre, p.o, &a, &b);
    const Eigen::Matrix<double, 6, 1> xi = a.ldlt().solve(-b);
    r->target_from_source = ExpRigid(xi) * r->target_from_source;
    // Converged, or stalled near it: pairs that switch back and forth between two poses
    // a fraction of a micrometre apart repeat the same step forever.
    const double step = xi.head<3>().norm() * 100 + xi.tail<3>().norm();
    if (step < converge_mm || (step < 10 * converge_mm && step > 0.9 * previous_step)) {
      r->converged = true;
      break;
    }
    previous_step = step;
  }
  return last;
}

// The coarse stage on every `stride`-th point of the Z-ordered source; the pairs it found
// seed the fine stage's bounds. A coarse stage that loses touch leaves the start as it was.
void CoarseStage(const IcpProblem& p, const PointCloud& ordered, int stride, std::vector<std::uint32_t>* pairs,
                 IcpResult* r) {
  const PointCloud coarse = EveryNth(ordered, stride);
  std::vector<std::uint32_t> coarse_pairs(coarse.size(), kNoPair);
  IcpResult c = *r;
  Iterate(p, coarse, p.o.max_iterations, 10 * p.o.convergence_mm, &coarse_pairs, &c);
  r->coarse_iterations = c.iterations;
  if (c.too_few_pairs) return;
  r->target_from_source = c.target_from_source;
  for (std::size_t k = 0; k < coarse_pairs.size(); ++k) (*pairs)[k * std::size_t(stride)] = coarse_pairs[k];
}

}  // namespace

IcpResult AlignPointToPlane(const PointCloud& source, const PointCloud& target, const KnnIndex& index,
                            const Rigid3d& init, const IcpOptions& o, const BoundaryTest* skip) {
  o.Check();
  SHERD_CHECK_INPUT(target.HasNormals(), "ICP: the target needs normals (EstimateNormals)");
  SHERD_CHECK_INPUT(index.size() == target.size(), "ICP: the index holds ", index.size(), " points, the target ",
                    target.size());
  SHERD_CHECK_INPUT(!source.empty() && !target.empty(), "ICP: empty point cloud");
  SHERD_CHECK_INPUT(!skip || skip->size() == target.size(), "ICP: a rim test of ", skip ? skip->size() : 0, " points for ",
                    target.size(), " target points");
  const IcpProblem p{target, index, init, o, skip,
                     o.prior_rotation_sigma_deg > 0 ? Centroid(target.positions) : Eigen::Vector3d::Zero()};
  IcpResult r;
  r.target_from_source = init;
  std::vector<std::uint32_t> pairs(source.size(), kNoPair);
  const PointCloud ordered = InZOrder(source);
  if (o.coarse_stride > 1 && long(source.size()) >= o.coarse_min_points)
    CoarseStage(p, ordered, o.coarse_stride, &pairs, &r);
  const System last = Iterate(p, ordered, o.max_iterations, o.convergence_mm, &pairs, &r);
  if (r.too_few_pairs) return r;
  // Converged, the last step moved the source by less than convergence_mm (ten times it
  // if stalled): the pairs it was computed from are the final ones to well within that,
  // and a pass is saved.
  const System final_state =
      r.converged ? last : Linearise(ordered, target, index, r.target_from_source, o, skip, &pairs);
  r.correspondences = final_state.pairs;
  r.fitness = double(final_state.pairs) / double(source.size());
  r.rmse_mm = final_state.pairs ? std::sqrt(final_state.sq_sum / double(final_state.pairs)) : 0;
  return r;
}

IcpResult AlignEdgePointsFirst(const PointCloud& source, const KnnIndex& source_index, const PointCloud& target,
                               const KnnIndex& target_index, const Rigid3d& init, const IcpOptions& o,
                               int refine_iterations, EdgeIcpReport* report) {
  SHERD_CHECK_INPUT(refine_iterations >= 1, "ICP: refine iterations must be >= 1");
  EdgePointsReport er;
  const std::vector<std::uint32_t> edges = EdgePointsOtsu(source, source_index, 16, &er);
  PointCloud edge_cloud;
  edge_cloud.positions.reserve(edges.size());
  for (auto i : edges) edge_cloud.positions.push_back(source.positions[i]);
  if (source.HasNormals())
    for (auto i : edges) edge_cloud.normals.push_back(source.normals[i]);
  const IcpResult first = edge_cloud.size() >= 6 ? AlignPointToPlane(edge_cloud, target, target_index, init, o) : IcpResult{};
  if (!first.ok()) return first;
  IcpOptions refine = o;
  refine.max_iterations = refine_iterations;
  IcpResult r = AlignPointToPlane(source, target, target_index, edge_cloud.size() >= 6 ? first.target_from_source : init, refine);
  r.iterations += first.iterations;
  r.coarse_iterations += first.coarse_iterations;
  if (report) report->edge_points = long(edges.size()), report->threshold_mm = er.threshold_mm, report->edges = first;
  return r;
}

Eigen::Matrix<double, 6, 6> IcpInformation(const PointCloud& source, const PointCloud& target, const KnnIndex& index,
                                           const Rigid3d& t, double max_correspondence_mm, const IcpOptions& options,
                                           const BoundaryTest* skip) {
  IcpOptions o = options;
  o.max_correspondence_mm = max_correspondence_mm;
  o.Check();
  SHERD_CHECK_INPUT(target.HasNormals(), "ICP: the target needs normals (EstimateNormals)");
  return Linearise(source, target, index, t, o, skip).jtj;
}

void EstimateNormals(PointCloud* cloud, int k, const Eigen::Vector3f& viewpoint) {
  const KnnIndex index(cloud->positions, 32);
  EstimateNormals(cloud, index, k, viewpoint);
}

void EstimateNormals(PointCloud* cloud, const KnnIndex& index, int k, const Eigen::Vector3f& viewpoint) {
  SHERD_CHECK_INPUT(k >= 3, "normal estimation needs k >= 3");
  SHERD_CHECK_INPUT(index.size() == cloud->size(), "normal estimation: the index holds ", index.size(),
                    " points, the cloud ", cloud->size());
  const std::size_t n = cloud->size();
  cloud->normals.assign(n, Eigen::Vector3f::UnitZ());
  if (n < 3) return;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 2048), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<std::uint32_t> idx;
    std::vector<float> d2;
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      index.Knn(cloud->positions[i], k, &idx, &d2);
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (auto j : idx) mean += cloud->positions[j].cast<double>();
      mean /= double(idx.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (auto j : idx) {
        const Eigen::Vector3d d = cloud->positions[j].cast<double>() - mean;
        cov += d * d.transpose();
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      Eigen::Vector3f nrm = eig.eigenvectors().col(0).cast<float>();  // the smallest spread
      if (nrm.dot(viewpoint - cloud->positions[i]) < 0) nrm = -nrm;
      cloud->normals[i] = nrm;
    }
  });
}

}  // namespace sherd
