// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/meshing/screened_poisson.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "common/base/error.h"
#include "common/geometry/knn.h"

namespace sherd {

void ScreenedPoissonOptions::Check() const {
  SHERD_CHECK_INPUT(voxel_mm > 0, "screened Poisson: voxel must be positive, not ", voxel_mm);
  SHERD_CHECK_INPUT(screening >= 0, "screened Poisson: screening must not be negative");
  SHERD_CHECK_INPUT(coarse_cells >= 4, "screened Poisson: the coarsest grid needs at least 4 cells");
  SHERD_CHECK_INPUT(band_cells >= 2, "screened Poisson: the band must be at least 2 cells wide");
  SHERD_CHECK_INPUT(max_iterations > 0 && tolerance > 0, "screened Poisson: iterations and tolerance must be positive");
  SHERD_CHECK_INPUT(area_neighbours >= 3, "screened Poisson: at least 3 neighbours for a point's area");
}

namespace {

struct Grid {
  Eigen::Vector3d origin;
  double step;
  std::array<int, 3> n;  // nodes per axis
  std::size_t size() const { return std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]); }
  std::size_t Index(int i, int j, int k) const {
    return std::size_t(i) + std::size_t(n[0]) * (std::size_t(j) + std::size_t(n[1]) * std::size_t(k));
  }
  std::size_t Stride(int axis) const {
    return axis == 0 ? 1 : axis == 1 ? std::size_t(n[0]) : std::size_t(n[0]) * std::size_t(n[1]);
  }
};

// The 8 nodes of the cell around a point and their trilinear weights.
struct Trilinear {
  std::array<std::size_t, 8> node;
  std::array<double, 8> w;
};

Eigen::Vector3d GridUnits(const Grid& g, const Eigen::Vector3f& p) { return (p.cast<double>() - g.origin) / g.step; }

Trilinear Weights(const Grid& g, const Eigen::Vector3f& p) {
  const Eigen::Vector3d u = GridUnits(g, p);
  std::array<int, 3> base;
  std::array<double, 3> t;
  for (int a = 0; a < 3; ++a) {
    base[std::size_t(a)] = std::clamp(int(std::floor(u[a])), 0, g.n[std::size_t(a)] - 2);
    t[std::size_t(a)] = std::clamp(u[a] - base[std::size_t(a)], 0.0, 1.0);
  }
  Trilinear s;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    s.node[std::size_t(c)] = g.Index(base[0] + dx, base[1] + dy, base[2] + dz);
    s.w[std::size_t(c)] = (dx ? t[0] : 1 - t[0]) * (dy ? t[1] : 1 - t[1]) * (dz ? t[2] : 1 - t[2]);
  }
  return s;
}

// Calls f(node, weight) for the 27 nodes of the quadratic B-spline at u (grid units), the
// indices clamped to [0, last]. V is splatted with it rather than trilinearly because χ, its
// integral, then crosses zero smoothly enough over a cell for the mesh's linear
// interpolation to find the crossing (a third nearer than with a tent).
template <typename F>
void Quadratic(const Grid& g, const Eigen::Vector3d& u, const std::array<int, 3>& last, F&& f) {
  std::array<std::array<double, 3>, 3> w;
  std::array<int, 3> centre;
  for (int a = 0; a < 3; ++a) {
    const double c = std::round(u[a]), t = u[a] - c;
    centre[std::size_t(a)] = int(c);
    w[std::size_t(a)] = {0.5 * (0.5 - t) * (0.5 - t), 0.75 - t * t, 0.5 * (0.5 + t) * (0.5 + t)};
  }
  auto at = [&](int a, int d) { return std::clamp(centre[std::size_t(a)] + d, 0, last[std::size_t(a)]); };
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        f(g.Index(at(0, dx), at(1, dy), at(2, dz)),
          w[0][std::size_t(dx + 1)] * w[1][std::size_t(dy + 1)] * w[2][std::size_t(dz + 1)]);
}

// A point's share of the surface: a disc out to its k-th neighbour holds k points.
std::vector<double> PointAreas(const PointCloud& c, int k) {
  const KnnIndex index(c.positions);
  std::vector<double> area(c.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, c.size()), [&](const auto& r) {
    std::vector<std::uint32_t> ids;
    std::vector<float> d2;
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      index.Knn(c.positions[i], k + 1, &ids, &d2);  // the point itself comes first
      area[i] = M_PI * double(d2.back()) / double(ids.size() - 1);
    }
  });
  return area;
}

// Sets every node within `reach` nodes of a set one along `axis` (a Chebyshev dilation when
// done along all three).
void Dilate(const Grid& g, int axis, int reach, std::vector<std::uint8_t>* mask) {
  const int b = (axis + 1) % 3, c = (axis + 2) % 3, len = g.n[std::size_t(axis)];
  const std::size_t stride = g.Stride(axis);
  tbb::parallel_for(0, g.n[std::size_t(c)], [&](int kc) {
    std::vector<std::uint8_t> line(static_cast<std::size_t>(len));
    for (int kb = 0; kb < g.n[std::size_t(b)]; ++kb) {
      std::array<int, 3> p{};
      p[std::size_t(b)] = kb, p[std::size_t(c)] = kc;
      const std::size_t first = g.Index(p[0], p[1], p[2]);
      int last = -reach - 1;
      for (int i = 0; i < len; ++i) {
        if ((*mask)[first + std::size_t(i) * stride]) last = i;
        line[std::size_t(i)] = i - last <= reach;
      }
      last = len + reach + 1;
      for (int i = len - 1; i >= 0; --i) {
        if ((*mask)[first + std::size_t(i) * stride]) last = i;
        line[std::size_t(i)] = line[std::size_t(i)] || last - i <= reach;
      }
      for (int i = 0; i < len; ++i) (*mask)[first + std::size_t(i) * stride] = line[std::size_t(i)];
    }
  });
}

// χ on a grid twice as fine, by trilinear interpolation.
std::vector<float> Upsample(const Grid& coarse, const std::vector<float>& chi, const Grid& fine) {
  std::vector<float> out(fine.size());
  tbb::parallel_for(0, fine.n[2], [&](int k) {
    for (int j = 0; j < fine.n[1]; ++j)
      for (int i = 0; i < fine.n[0]; ++i) {
        const int ci = i >> 1, cj = j >> 1, ck = k >> 1;
        const int di = i & 1, dj = j & 1, dk = k & 1;
        float sum = 0;
        for (int c = 0; c < 8; ++c) {
          const int ox = c & 1, oy = (c >> 1) & 1, oz = (c >> 2) & 1;
          if ((ox && !di) || (oy && !dj) || (oz && !dk)) continue;
          const float w = (di ? 0.5f : 1.0f) * (dj ? 0.5f : 1.0f) * (dk ? 0.5f : 1.0f);
          sum += w * chi[coarse.Index(ci + ox, cj + oy, ck + oz)];
        }
        out[fine.Index(i, j, k)] = sum;
      }
  });
  return out;
}

struct Oriented {
  const PointCloud* cloud;
  std::vector<double> area;
};

// One grid's system, over its unknowns (the active nodes):
//   (L + Sᵀ B S) u = div + (fixed neighbours' χ)
// L the graph Laplacian of the grid's edges (natural boundary at the border), S the
// points' trilinear weights, B = α a_p / h² their screening. Inactive nodes keep χ.
class LevelSystem {
 public:
  LevelSystem(const Grid& g, const Oriented& pts, double alpha, const std::vector<std::uint8_t>& active,
              const std::vector<float>& chi) {
    const std::size_t n = g.size();
    slot_.assign(n, -1);
    for (std::size_t i = 0; i < n; ++i)
      if (active[i]) {
        slot_[i] = std::int32_t(nodes_.size());
        nodes_.push_back(std::uint32_t(i));
      }
    const std::size_t m = nodes_.size();
    nbr_.resize(m);
    diag_.assign(m, 0);
    rhs_.assign(m, 0);
    tbb::parallel_for(std::size_t(0), m, [&](std::size_t s) {
      const std::size_t rest = nodes_[s];
      const int p[3] = {int(rest % std::size_t(g.n[0])), int((rest / std::size_t(g.n[0])) % std::size_t(g.n[1])),
                        int(rest / (std::size_t(g.n[0]) * std::size_t(g.n[1])))};
      int e = 0;
      for (int a = 0; a < 3; ++a)
        for (int dir = -1; dir <= 1; dir += 2) {
          std::int32_t& to = nbr_[s][std::size_t(e++)];
          const int q = p[a] + dir;
          if (q < 0 || q >= g.n[std::size_t(a)]) {
            to = kOutside;
            continue;
          }
          const std::size_t j = dir > 0 ? rest + g.Stride(a) : rest - g.Stride(a);
          to = slot_[j];
          diag_[s] += 1;
          if (to < 0) rhs_[s] += chi[j];
        }
    });
    const double h = g.step;
    points_.resize(pts.cloud->size());
    for (std::size_t i = 0; i < pts.cloud->size(); ++i) {
      const Eigen::Vector3d x = GridUnits(g, pts.cloud->positions[i]);
      const Eigen::Vector3d nrm = pts.cloud->normals[i].cast<double>();
      // The divergence of V, splatted on each axis's edge midpoints: an edge from node i to
      // i + e_a carries g = a_p n_a w / h² and adds −g at i, +g at i + e_a.
      for (int a = 0; a < 3; ++a) {
        std::array<int, 3> last{g.n[0] - 1, g.n[1] - 1, g.n[2] - 1};
        --last[std::size_t(a)];
        Eigen::Vector3d u = x;
        u[a] -= 0.5;
        const double scale = pts.area[i] * nrm[a] / (h * h);
        Quadratic(g, u, last, [&](std::size_t lo, double w) {
          Add(lo, -scale * w);
          Add(lo + g.Stride(a), scale * w);
        });
      }
      Screen& sc = points_[i];
      sc.beta = alpha * pts.area[i] / (h * h);
      const Trilinear t = Weights(g, pts.cloud->positions[i]);
      for (int c = 0; c < 8; ++c) {
        sc.slot[std::size_t(c)] = slot_[t.node[std::size_t(c)]];
        sc.w[std::size_t(c)] = t.w[std::size_t(c)];
        if (sc.slot[std::size_t(c)] < 0) throw Error("screened Poisson: a point outside its grid's band");
        diag_[std::size_t(sc.slot[std::size_t(c)])] += sc.beta * sc.w[std::size_t(c)] * sc.w[std::size_t(c)];
      }
    }
  }

  std::size_t unknowns() const { return nodes_.size(); }

  // Preconditioned conjugate gradients from χ's current values; writes the result to χ.
  void Solve(std::vector<float>* chi, int max_iterations, double tolerance, PoissonGridReport* rep) const {
    const std::size_t m = nodes_.size();
    std::vector<double> u(m), r(m), z(m), p(m), q(m);
    for (std::size_t s = 0; s < m; ++s) u[s] = (*chi)[nodes_[s]];
    Apply(u, &q);
    for (std::size_t s = 0; s < m; ++s) r[s] = rhs_[s] - q[s];
    const double norm_b = std::sqrt(Dot(rhs_, rhs_));
    const double goal = tolerance * std::max(norm_b, 1e-300);
    for (std::size_t s = 0; s < m; ++s) z[s] = r[s] / diag_[s];
    p = z;
    double rz = Dot(r, z);
    int it = 0;
    double norm_r = std::sqrt(Dot(r, r));
    for (; it < max_iterations && norm_r > goal; ++it) {
      Apply(p, &q);
      const double step = rz / Dot(p, q);
      tbb::parallel_for(std::size_t(0), m, [&](std::size_t s) {
        u[s] += step * p[s];
        r[s] -= step * q[s];
        z[s] = r[s] / diag_[s];
      });
      const double rz_next = Dot(r, z);
      const double beta = rz_next / rz;
      rz = rz_next;
      tbb::parallel_for(std::size_t(0), m, [&](std::size_t s) { p[s] = z[s] + beta * p[s]; });
      norm_r = std::sqrt(Dot(r, r));
    }
    for (std::size_t s = 0; s < m; ++s) (*chi)[nodes_[s]] = float(u[s]);
    rep->iterations = it;
    rep->relative_residual = norm_b > 0 ? norm_r / norm_b : 0;
  }

 private:
  static constexpr std::int32_t kOutside = std::numeric_limits<std::int32_t>::min();
  struct Screen {
    std::array<std::int32_t, 8> slot;
    std::array<double, 8> w;
    double beta;
  };

  void Add(std::size_t node, double v) {
    const std::int32_t s = slot_[node];
    if (s < 0) throw Error("screened Poisson: a point's normal splat outside its grid's band");
    rhs_[std::size_t(s)] += v;
  }

  void Apply(const std::vector<double>& u, std::vector<double>* out) const {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nodes_.size()), [&](const auto& range) {
      for (std::size_t s = range.begin(); s < range.end(); ++s) {
        double v = 0;
        int degree = 0;
        for (std::int32_t to : nbr_[s]) {
          if (to == kOutside) continue;
          ++degree;
          if (to >= 0) v -= u[std::size_t(to)];
        }
        (*out)[s] = v + degree * u[s];
      }
    });
    // The screening scatters to shared nodes, so it runs in one thread; it is a small
    // part of the work (8 nodes per point against 7 per unknown).
    for (const Screen& sc : points_) {
      double at = 0;
      for (int c = 0; c < 8; ++c) at += sc.w[std::size_t(c)] * u[std::size_t(sc.slot[std::size_t(c)])];
      at *= sc.beta;
      for (int c = 0; c < 8; ++c) (*out)[std::size_t(sc.slot[std::size_t(c)])] += at * sc.w[std::size_t(c)];
    }
  }

  static double Dot(const std::vector<double>& a, const std::vector<double>& b) {
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, a.size()), 0.0,
        [&](const auto& r, double sum) {
          for (std::size_t i = r.begin(); i < r.end(); ++i) sum += a[i] * b[i];
          return sum;
        },
        std::plus<double>());
  }

  std::vector<std::int32_t> slot_;
  std::vector<std::uint32_t> nodes_;
  std::vector<std::array<std::int32_t, 6>> nbr_;
  std::vector<double> diag_, rhs_;
  std::vector<Screen> points_;
};

// The grids, coarsest first: each twice as fine as the last, all sharing one origin, the
// coarsest about `coarse_cells` across with three cells of margin round the points.
std::vector<Grid> Grids(const BoundingBox& box, const ScreenedPoissonOptions& o) {
  const Eigen::Vector3d lo = box.min.cast<double>(), hi = box.max.cast<double>();
  const double extent = std::max((hi - lo).maxCoeff(), o.voxel_mm);
  const int levels = std::max(0, int(std::ceil(std::log2(extent / (o.voxel_mm * o.coarse_cells)))));
  const double coarse = o.voxel_mm * std::ldexp(1.0, levels);
  std::array<int, 3> cells;
  // A margin of a tenth of the size (at least 3 coarse cells) each side: where the points
  // leave a hole, the surface that closes it bulges out towards the border.
  const int margin = std::max(3, int(std::ceil(0.1 * extent / coarse)));
  for (int a = 0; a < 3; ++a) cells[std::size_t(a)] = int(std::ceil((hi[a] - lo[a]) / coarse)) + 2 * margin;
  const double fine_nodes = double(cells[0] << levels) * double(cells[1] << levels) * double(cells[2] << levels);
  SHERD_CHECK_INPUT(fine_nodes < 5e8, "screened Poisson: a ", o.voxel_mm, " mm grid over ", extent, " mm has ",
                    fine_nodes, " nodes; choose a coarser voxel");
  std::vector<Grid> grids;
  for (int l = 0; l <= levels; ++l) {
    Grid g;
    g.step = coarse / std::ldexp(1.0, l);
    for (int a = 0; a < 3; ++a) g.n[std::size_t(a)] = (cells[std::size_t(a)] << l) + 1;
    g.origin = 0.5 * (lo + hi) - 0.5 * coarse * Eigen::Vector3d(cells[0], cells[1], cells[2]);
    grids.push_back(g);
  }
  return grids;
}

}  // namespace

VoxelField ScreenedPoissonField(const PointCloud& cloud, const ScreenedPoissonOptions& o,
                                ScreenedPoissonReport* report) {
  o.Check();
  cloud.Check();
  SHERD_CHECK_INPUT(cloud.HasNormals(), "screened Poisson: the cloud needs normals");
  SHERD_CHECK_INPUT(cloud.size() > std::size_t(o.area_neighbours), "screened Poisson: only ", cloud.size(), " points");
  Oriented pts{&cloud, PointAreas(cloud, o.area_neighbours)};
  double total_area = 0;
  for (double a : pts.area) total_area += a;
  SHERD_CHECK_INPUT(total_area > 0, "screened Poisson: the ", cloud.size(),
                    " points cover no area (all in one place?)");
  // Outward normals make Σ a_p n_p·(p − c) positive (three times the volume, for a closed
  // surface); inward ones are turned round, since the border is held outside.
  const BoundingBox box = cloud.Bounds();
  const Eigen::Vector3d centre = 0.5 * (box.min + box.max);
  double outward = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    outward += pts.area[i] * cloud.normals[i].cast<double>().dot(cloud.positions[i].cast<double>() - centre);
  PointCloud flipped;
  if (outward < 0) {
    flipped.positions = cloud.positions;
    for (const auto& n : cloud.normals) flipped.normals.push_back(-n);
    pts.cloud = &flipped;
  }
  const std::vector<Grid> grids = Grids(box, o);
  ScreenedPoissonReport rep;
  // The indicator is −½ inside and +½ outside (KH13's χ − ½); the coarsest grid's border is
  // held at +½ (a Dirichlet condition), so no surface can leave the grid open.
  std::vector<float> chi(grids[0].size(), 0.5f);
  for (std::size_t l = 0; l < grids.size(); ++l) {
    const Grid& g = grids[l];
    std::vector<std::uint8_t> band;
    if (l == 0) {
      band.assign(g.size(), 0);
      for (int k = 1; k + 1 < g.n[2]; ++k)
        for (int j = 1; j + 1 < g.n[1]; ++j)
          for (int i = 1; i + 1 < g.n[0]; ++i) band[g.Index(i, j, k)] = 1;
    } else {
      chi = Upsample(grids[l - 1], chi, g);
      band.assign(g.size(), 0);
      for (const auto& x : cloud.positions) {
        const Trilinear t = Weights(g, x);
        for (std::size_t node : t.node) band[node] = 1;
      }
      for (int a = 0; a < 3; ++a) Dilate(g, a, o.band_cells, &band);
    }
    const LevelSystem system(g, pts, o.screening, band, chi);
    PoissonGridReport gr;
    gr.step_mm = g.step;
    gr.nodes = long(g.size());
    gr.unknowns = long(system.unknowns());
    system.Solve(&chi, o.max_iterations, o.tolerance, &gr);
    rep.grids.push_back(gr);
  }
  const Grid& g = grids.back();
  // The surface is χ's level at the points (KH13 §4.4), weighted by their areas.
  double sum = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Trilinear t = Weights(g, cloud.positions[i]);
    double at = 0;
    for (int c = 0; c < 8; ++c) at += t.w[std::size_t(c)] * chi[t.node[std::size_t(c)]];
    sum += pts.area[i] * at;
  }
  rep.iso = sum / total_area;
  VoxelField f;
  f.origin = g.origin;
  f.step = g.step;
  f.nx = g.n[0], f.ny = g.n[1], f.nz = g.n[2];
  f.values.resize(g.size());
  tbb::parallel_for(std::size_t(0), g.size(), [&](std::size_t i) { f.values[i] = float(chi[i] - rep.iso); });
  if (report) *report = rep;
  return f;
}

}  // namespace sherd
