// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/contour.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <tuple>

#include <Eigen/Eigenvalues>

#include "common/base/error.h"
#include "common/geometry/knn.h"

namespace sherd {

using Eigen::Vector3d;
using Curve = std::vector<Vector3d>;

void ContourOptions::Check() const {
  SHERD_CHECK_INPUT(contraction_radius > 0 && contraction_passes >= 0 && link > 0 && smoothing >= 0,
                    "contour: radii and passes must be positive");
  SHERD_CHECK_INPUT(min_length > 0 && side_radius > 0, "contour: lengths must be positive");
  SHERD_CHECK_INPUT(cusp_window >= 1 && cusp_turn_deg > 0 && cusp_turn_deg < 180,
                    "contour: cusp window >= 1 and turn in (0, 180) degrees");
}

double GeodesicLength(const Curve& p, bool closed) {
  double l = 0;
  for (std::size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  if (closed && p.size() > 2) l += (p.front() - p.back()).norm();
  return l;
}

Curve ResampleCurve(const Curve& in, bool closed, double step) {
  if (in.size() < 2) return in;
  Curve p = in;
  if (closed) p.push_back(in.front());
  const double length = GeodesicLength(p, false);
  const int n = std::max(2, int(std::lround(length / step)) + (closed ? 0 : 1));
  const double h = closed ? length / n : length / (n - 1);
  Curve out;
  std::size_t seg = 1;
  double walked = 0;
  for (int k = 0; k < n; ++k) {
    const double at = std::min(k * h, length);
    while (seg + 1 < p.size() && walked + (p[seg] - p[seg - 1]).norm() < at) walked += (p[seg] - p[seg - 1]).norm(), ++seg;
    const double len = (p[seg] - p[seg - 1]).norm();
    out.push_back(p[seg - 1] + (p[seg] - p[seg - 1]) * (len > 0 ? std::clamp((at - walked) / len, 0.0, 1.0) : 0.0));
  }
  return out;
}

namespace {

int Wrap(int i, int n) { return ((i % n) + n) % n; }

// Gaussian smoothing along the curve; an open curve's ends are held.
Curve Smooth(const Curve& p, bool closed, double sigma) {
  const int n = int(p.size()), r = int(std::ceil(3 * sigma));
  if (sigma <= 0 || n < 3) return p;
  Curve out(p.size());
  for (int i = 0; i < n; ++i) {
    Vector3d sum = Vector3d::Zero();
    double w = 0;
    const int reach = closed ? r : std::min({r, i, n - 1 - i});
    for (int d = -reach; d <= reach; ++d) {
      const double g = std::exp(-0.5 * d * d / (sigma * sigma));
      sum += g * p[std::size_t(Wrap(i + d, n))], w += g;
    }
    out[std::size_t(i)] = sum / w;
  }
  return out;
}

std::vector<Eigen::Vector3f> ToFloat(const Curve& p) {
  std::vector<Eigen::Vector3f> out;
  for (const auto& v : p) out.push_back(v.cast<float>());
  return out;
}

// Each point pulled onto the strip's mid-line: to its neighbours' mean, but only across
// their principal direction (the strip's), so that the points do not bunch along it.
Curve Contract(Curve p, double radius, int passes) {
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  for (int pass = 0; pass < passes; ++pass) {
    const auto f = ToFloat(p);
    const KnnIndex index(f);
    Curve next(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      index.Radius(f[i], float(radius), &idx, &d2, false);
      Vector3d mean = Vector3d::Zero();
      for (auto j : idx) mean += p[j];
      mean /= double(std::max<std::size_t>(1, idx.size()));
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (auto j : idx) cov += (p[j] - mean) * (p[j] - mean).transpose();
      const Vector3d t = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(2);
      next[i] = idx.size() < 3 ? p[i] : Vector3d(mean + (p[i] - mean).dot(t) * t);
    }
    p = std::move(next);
  }
  return p;
}

// One point per occupied cell of size `cell`: the mean of its points.
Curve Thin(const Curve& p, double cell) {
  std::map<std::tuple<long, long, long>, std::pair<Vector3d, int>> cells;
  for (const auto& v : p) {
    const auto key = std::make_tuple(std::lround(std::floor(v.x() / cell)), std::lround(std::floor(v.y() / cell)),
                                     std::lround(std::floor(v.z() / cell)));
    auto [it, fresh] = cells.try_emplace(key, Vector3d::Zero(), 0);
    it->second.first += v, ++it->second.second;
  }
  Curve out;
  for (const auto& [key, c] : cells) out.push_back(c.first / c.second);
  return out;
}

struct Tree {
  std::vector<std::vector<std::pair<int, double>>> adjacent;
};

// Kruskal's minimum spanning forest over the links no longer than `link`.
Tree SpanningForest(const Curve& p, double link) {
  const auto f = ToFloat(p);
  const KnnIndex index(f);
  std::vector<std::tuple<double, int, int>> edges;
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  for (std::size_t i = 0; i < p.size(); ++i) {
    index.Radius(f[i], float(link), &idx, &d2, false);
    for (std::size_t k = 0; k < idx.size(); ++k)
      if (idx[k] > i) edges.emplace_back(std::sqrt(double(d2[k])), int(i), int(idx[k]));
  }
  std::sort(edges.begin(), edges.end());
  std::vector<int> root(p.size());
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int x) {
    while (root[std::size_t(x)] != x) x = root[std::size_t(x)] = root[std::size_t(root[std::size_t(x)])];
    return x;
  };
  Tree t;
  t.adjacent.resize(p.size());
  for (const auto& [d, a, b] : edges) {
    const int ra = find(a), rb = find(b);
    if (ra == rb) continue;
    root[std::size_t(ra)] = rb;
    t.adjacent[std::size_t(a)].emplace_back(b, d);
    t.adjacent[std::size_t(b)].emplace_back(a, d);
  }
  return t;
}

// Distances through the tree from `from`, and each node's parent on the way.
std::pair<std::vector<double>, std::vector<int>> Reach(const Tree& t, int from) {
  std::vector<double> dist(t.adjacent.size(), -1);
  std::vector<int> parent(t.adjacent.size(), -1), stack{from};
  dist[std::size_t(from)] = 0;
  while (!stack.empty()) {
    const int u = stack.back();
    stack.pop_back();
    for (const auto& [v, d] : t.adjacent[std::size_t(u)])
      if (dist[std::size_t(v)] < 0) dist[std::size_t(v)] = dist[std::size_t(u)] + d, parent[std::size_t(v)] = u, stack.push_back(v);
  }
  return {dist, parent};
}

// Each tree's longest path (its diameter, by two sweeps): the curve; spurs are left out.
std::vector<Curve> LongestPaths(const Curve& p, const Tree& t) {
  std::vector<char> done(p.size(), 0);
  std::vector<Curve> out;
  for (std::size_t s = 0; s < p.size(); ++s) {
    if (done[s]) continue;
    const auto first = Reach(t, int(s));
    int u = int(s);
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (first.first[i] >= 0) done[i] = 1;
      if (first.first[i] > first.first[std::size_t(u)]) u = int(i);
    }
    const auto second = Reach(t, u);
    int v = u;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (second.first[i] > second.first[std::size_t(v)]) v = int(i);
    Curve path;
    for (int x = v; x >= 0; x = second.second[std::size_t(x)]) path.push_back(p[std::size_t(x)]);
    out.push_back(std::move(path));
  }
  return out;
}

// Curves one at a time, longest first: each the longest path through the forest of the
// points left, which then loses the points within `clear` of it. A tree's longest path
// leaves out its branches (a strip forks where three shards met); peeling finds them next.
std::vector<Curve> Peel(Curve points, double link, double min_length, double clear) {
  std::vector<Curve> out;
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  while (points.size() > 2) {
    std::vector<Curve> paths = LongestPaths(points, SpanningForest(points, link));
    auto longest = std::max_element(paths.begin(), paths.end(), [](const Curve& a, const Curve& b) {
      return GeodesicLength(a, false) < GeodesicLength(b, false);
    });
    if (GeodesicLength(*longest, false) < min_length) break;
    const auto f = ToFloat(*longest);
    const KnnIndex near(f);
    Curve rest;
    for (const auto& p : points) {
      std::uint32_t j;
      float d;
      if (!near.NearestWithin(p.cast<float>(), float(clear * clear), &j, &d)) rest.push_back(p);
    }
    out.push_back(std::move(*longest));
    points = std::move(rest);
  }
  return out;
}

// What the skins say at each contour point: their normals' common axis, the direction
// into the shard (towards the wall's points, across the contour) and the wall's thickness
// (the two skins' mean offsets along the axis apart).
void Sides(const AnalysedFragment& f, const KnnIndex& intact_index, const std::vector<std::uint32_t>& intact,
           double radius, BreakContour* c) {
  const int n = int(c->size());
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  for (int i = 0; i < n; ++i) {
    const Vector3d p = c->points[std::size_t(i)];
    const Vector3d t = (c->points[std::size_t(c->closed ? Wrap(i + 1, n) : std::min(i + 1, n - 1))] -
                        c->points[std::size_t(c->closed ? Wrap(i - 1, n) : std::max(i - 1, 0))])
                           .normalized();
    intact_index.Radius(p.cast<float>(), float(radius), &idx, &d2, false);
    Eigen::Matrix3d nn = Eigen::Matrix3d::Zero();
    Vector3d towards = Vector3d::Zero();
    for (auto j : idx) {
      const Vector3d nj = f.sample.normals[intact[j]].cast<double>();
      nn += nj * nj.transpose();
      towards += f.sample.positions[intact[j]].cast<double>() - p;
    }
    Vector3d axis = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(nn).eigenvectors().col(2);
    axis -= axis.dot(t) * t;
    axis = axis.norm() > 1e-6 ? axis.normalized() : t.unitOrthogonal();
    Vector3d in = towards - towards.dot(t) * t - towards.dot(axis) * axis;
    // The skins: the outer tenths of the wall's points along the axis (a break face's
    // points that escaped the labels lie between them).
    std::vector<double> h;
    for (auto j : idx) h.push_back((f.sample.positions[intact[j]].cast<double>() - p).dot(axis));
    double thickness = 0;
    if (h.size() >= 10) {
      std::sort(h.begin(), h.end());
      const double low = h[h.size() / 10], high = h[h.size() - 1 - h.size() / 10];
      if (low < 0 && high > 0) thickness = high - low;
    }
    c->axis.push_back(idx.empty() ? Vector3d::UnitZ() : axis);
    c->inward.push_back(in.norm() > 0 ? in.normalized() : Vector3d::Zero());
    c->thickness.push_back(thickness);
  }
}

// ContourOptions::lip_share: whether the input's normals round the point sweep evenly
// from skin to skin.
bool OnLip(const PointCloud& input, const KnnIndex& index, const Vector3d& p, const Vector3d& axis, double radius,
           double share) {
  std::vector<std::uint32_t> idx;
  std::vector<float> d2;
  index.Radius(p.cast<float>(), float(radius), &idx, &d2, false);
  int between = 0, oblique = 0;
  for (auto j : idx) {
    const double a = std::acos(std::min(1.0, std::abs(input.normals[j].cast<double>().dot(axis)))) * 180 / M_PI;
    between += a > 25;
    oblique += a > 25 && a < 65;
  }
  return between >= 8 && oblique > share * between;
}

// Each flag as most of those within `reach` steps have it.
std::vector<std::uint8_t> Majority(const std::vector<std::uint8_t>& flag, bool closed, int reach) {
  const int n = int(flag.size());
  std::vector<std::uint8_t> out(flag.size());
  for (int i = 0; i < n; ++i) {
    int on = 0, all = 0;
    for (int d = -reach; d <= reach; ++d) {
      const int j = closed ? Wrap(i + d, n) : i + d;
      if (j >= 0 && j < n) on += flag[std::size_t(j)], ++all;
    }
    out[std::size_t(i)] = 2 * on > all;
  }
  return out;
}

// The contour cut where it runs over a lip: its runs of break points, each a contour.
std::vector<BreakContour> CutLips(BreakContour c, const std::vector<std::uint8_t>& lip, double min_points,
                                  std::vector<Vector3d>* lips) {
  const int n = int(c.size());
  int first = 0;  // a closed contour is walked from a lip point, so no run wraps
  while (c.closed && first < n && !lip[std::size_t(first)]) ++first;
  if (first == n) return {std::move(c)};
  std::vector<BreakContour> out;
  BreakContour run;
  auto flush = [&] {
    if (double(run.size()) >= min_points) out.push_back(std::move(run));
    run = BreakContour();
  };
  for (int k = 0; k < n; ++k) {
    const std::size_t i = std::size_t((first + k) % n);
    if (lip[i]) {
      if (lips) lips->push_back(c.points[i]);
      flush();
      continue;
    }
    run.step = c.step;
    run.points.push_back(c.points[i]), run.axis.push_back(c.axis[i]), run.inward.push_back(c.inward[i]);
    run.thickness.push_back(c.thickness[i]);
  }
  flush();
  return out;
}

}  // namespace

std::vector<double> Curvature(const Curve& p, bool closed, int w) {
  const int n = int(p.size());
  std::vector<double> k(p.size(), 0);
  if (n < 2 * w + 1) return k;
  for (int i = 0; i < n; ++i) {
    if (!closed && (i < w || i >= n - w)) continue;
    const Vector3d a = p[std::size_t(Wrap(i - w, n))], b = p[std::size_t(i)], c = p[std::size_t(Wrap(i + w, n))];
    const Vector3d d1 = (c - a) / 2, d2 = c - 2 * b + a;  // over w steps: the scale cancels in eq. 3.1
    const double norm = d1.norm();
    k[std::size_t(i)] = norm > 0 ? d1.cross(d2).norm() / (norm * norm * norm) : 0;
  }
  if (!closed)
    for (int i = 0; i < n; ++i) k[std::size_t(i)] = k[std::size_t(std::clamp(i, w, n - 1 - w))];
  return k;
}

std::vector<int> FindCusps(const std::vector<double>& k, bool closed, int w, double step, double turn_deg) {
  const int n = int(k.size());
  const double cut = turn_deg * M_PI / 180 / (2 * w * step);
  std::vector<int> out;
  for (int i = 0; i < n; ++i) {
    if (!closed && (i < w || i >= n - w)) continue;
    if (k[std::size_t(i)] < cut) continue;
    bool peak = true;
    for (int d = -w; d <= w && peak; ++d) {
      const int j = closed ? Wrap(i + d, n) : std::clamp(i + d, 0, n - 1);
      peak = k[std::size_t(j)] < k[std::size_t(i)] || (k[std::size_t(j)] == k[std::size_t(i)] && j >= i);
    }
    if (peak) out.push_back(i);
  }
  return out;
}

std::vector<BreakContour> ExtractContours(const AnalysedFragment& f, const ContourOptions& o,
                                          std::vector<Vector3d>* lips) {
  o.Check();
  const double s = f.spacing_mm;
  Curve strip;
  std::vector<std::uint32_t> intact;
  for (std::size_t i = 0; i < f.sample.size(); ++i)
    (f.fracture[i] ? void(strip.push_back(f.sample.positions[i].cast<double>())) : intact.push_back(std::uint32_t(i)));
  if (strip.size() < 20 || intact.size() < 20 || !f.segmented) return {};
  const Curve pulled = Thin(Contract(strip, o.contraction_radius * s, o.contraction_passes), s);
  std::vector<Eigen::Vector3f> intact_points;
  for (auto i : intact) intact_points.push_back(f.sample.positions[i]);
  const KnnIndex intact_index(intact_points);
  std::unique_ptr<KnnIndex> input_index;
  if (f.input.HasNormals()) input_index = std::make_unique<KnnIndex>(f.input.positions);
  std::vector<BreakContour> out;
  for (const Curve& path : Peel(pulled, o.link * s, o.min_length * s, 2 * s)) {
    BreakContour c;
    c.closed = (path.front() - path.back()).norm() < 2 * o.link * s;
    c.points = ResampleCurve(Smooth(ResampleCurve(path, c.closed, s), c.closed, o.smoothing), c.closed, s);
    c.step = GeodesicLength(c.points, c.closed) / double(c.closed ? c.size() : c.size() - 1);
    Sides(f, intact_index, intact, o.side_radius * s, &c);
    std::vector<std::uint8_t> lip(c.size(), 0);
    if (input_index)
      for (std::size_t i = 0; i < c.size(); ++i)
        lip[i] = c.thickness[i] > 0 && OnLip(f.input, *input_index, c.points[i], c.axis[i], c.thickness[i], o.lip_share);
    lip = Majority(lip, c.closed, o.cusp_window);
    for (BreakContour& piece : CutLips(std::move(c), lip, o.min_length, lips)) {
      piece.curvature = Curvature(piece.points, piece.closed, o.cusp_window);
      piece.cusps = FindCusps(piece.curvature, piece.closed, o.cusp_window, piece.step, o.cusp_turn_deg);
      out.push_back(std::move(piece));
    }
  }
  std::sort(out.begin(), out.end(), [](const BreakContour& a, const BreakContour& b) { return a.size() > b.size(); });
  return out;
}

double ContourThickness(const std::vector<BreakContour>& contours) {
  std::vector<double> t;
  for (const auto& c : contours)
    for (double v : c.thickness)
      if (v > 0) t.push_back(v);
  if (t.empty()) return 0;
  std::nth_element(t.begin(), t.begin() + long(t.size() / 2), t.end());
  return t[t.size() / 2];
}

}  // namespace sherd
