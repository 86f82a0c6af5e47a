// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/contour_match.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/imgproc.hpp>

#include "common/base/error.h"
#include "common/geometry/knn.h"

namespace sherd {

using Eigen::Vector3d;

void ContourMatchOptions::Check() const {
  SHERD_CHECK_INPUT(segment >= 12 && anchor_shift >= 1 && ltsa_neighbours >= 4 && ltsa_neighbours <= segment,
                    "contour matching: segment >= 12 steps, anchor shift >= 1, 4 <= LTSA neighbours <= segment");
  SHERD_CHECK_INPUT(tau >= 0 && tau < 1, "contour matching: tau must be in [0, 1)");
  SHERD_CHECK_INPUT(candidates >= 1 && extend >= 1 && max_segment >= segment, "contour matching: search bounds");
  SHERD_CHECK_INPUT(reach > 0 && axis_deg > 0 && axis_deg < 90 && icp_iterations >= 1, "contour matching: tolerances");
}

Eigen::MatrixXd Ltsa(const std::vector<Vector3d>& x, int d, int k) {
  const int m = int(x.size());
  k = std::min(k, m);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(m, m);
  for (int i = 0; i < m; ++i) {
    // Local coordinates: the neighbourhood's principal directions (its SVD's left vectors).
    const int lo = std::clamp(i - k / 2, 0, m - k);
    Eigen::MatrixXd X(k, 3);
    for (int j = 0; j < k; ++j) X.row(j) = x[std::size_t(lo + j)].transpose();
    X.rowwise() -= X.colwise().mean();
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(X, Eigen::ComputeThinU);
    Eigen::MatrixXd G(k, d + 1);
    G.col(0).setConstant(1 / std::sqrt(double(k)));
    G.rightCols(d) = svd.matrixU().leftCols(d);
    B.block(lo, lo, k, k) += Eigen::MatrixXd::Identity(k, k) - G * G.transpose();
  }
  // The alignment's d + 1 smallest eigenvectors span the constant and the embedding; the
  // solver may return any basis of a (near-)degenerate space, so the constant is taken out
  // of all d + 1 explicitly and the embedding is the rest's principal d directions.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(B);
  Eigen::MatrixXd v = es.eigenvectors().leftCols(d + 1);
  v.rowwise() -= v.colwise().mean();
  const Eigen::JacobiSVD<Eigen::MatrixXd> basis(v, Eigen::ComputeThinU);
  Eigen::MatrixXd t = basis.matrixU().leftCols(d) * std::sqrt(double(m));
  if (d != 2) return t;
  // Within the plane, the first coordinate along the points' order (their arc length).
  Eigen::VectorXd order = Eigen::VectorXd::LinSpaced(m, 0, m - 1);
  order.array() -= order.mean();
  const Eigen::Vector2d along = (t.transpose() * order).normalized();
  Eigen::Matrix2d turn;
  turn << along.x(), -along.y(), along.y(), along.x();
  return t * turn;
}

Raster RasterisePolygon(const Eigen::MatrixXd& p) {
  constexpr int kShift = 4;
  std::vector<cv::Point> pts;
  for (int i = 0; i < p.rows(); ++i)
    pts.emplace_back(int(std::lround((p(i, 0) + 2.5) / 5 * 64 * (1 << kShift))),
                     int(std::lround((p(i, 1) + 2.5) / 5 * 64 * (1 << kShift))));
  cv::Mat img(64, 64, CV_8U, cv::Scalar(0));
  const std::vector<std::vector<cv::Point>> polys{pts};
  cv::fillPoly(img, polys, cv::Scalar(1), cv::LINE_8, kShift);
  Raster r{};
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      if (img.at<std::uint8_t>(y, x)) r[std::size_t(y)] |= std::uint64_t(1) << x;
  return r;
}

double RasterIoU(const Raster& a, const Raster& b) {
  int inter = 0, uni = 0;
  for (std::size_t i = 0; i < a.size(); ++i) inter += std::popcount(a[i] & b[i]), uni += std::popcount(a[i] | b[i]);
  return uni > 0 ? double(inter) / uni : 0;
}

namespace {

}  // namespace

Eigen::MatrixXd AlignEmbedding(const Eigen::MatrixXd& from, const Eigen::MatrixXd& to) {
  // Orthogonal Procrustes: the 2 x 2 rotation or reflection taking `from` nearest `to`.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(from.transpose() * to, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return from * (svd.matrixU() * svd.matrixV().transpose());
}

SegmentIoU CompareEmbeddings(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  SegmentIoU out;
  const Raster ra = RasterisePolygon(a);
  for (int rev = 0; rev < 2 && a.rows() == b.rows(); ++rev) {
    const Eigen::MatrixXd br = rev ? Eigen::MatrixXd(b.colwise().reverse()) : b;
    const double iou = RasterIoU(ra, RasterisePolygon(AlignEmbedding(br, a)));
    if (iou > out.iou) out = {iou, rev == 1};
  }
  return out;
}

std::vector<int> MinimumSpanningTree(int nodes, const std::vector<ScoredEdge>& edges, double tau) {
  std::vector<int> order(edges.size());
  std::iota(order.begin(), order.end(), 0);
  // Lowest non-matching weight first: highest score; ties keep the edges' order.
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return edges[std::size_t(x)].score > edges[std::size_t(y)].score; });
  std::vector<int> root(std::size_t(std::max(nodes, 0)));
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int x) {
    while (root[std::size_t(x)] != x) x = root[std::size_t(x)] = root[std::size_t(root[std::size_t(x)])];
    return x;
  };
  std::vector<int> taken;
  for (int e : order) {
    const ScoredEdge& s = edges[std::size_t(e)];
    if (s.score <= tau || s.a < 0 || s.b < 0 || s.a >= nodes || s.b >= nodes) continue;
    const int ra = find(s.a), rb = find(s.b);
    if (ra == rb) continue;
    root[std::size_t(ra)] = rb;
    taken.push_back(e);
  }
  return taken;
}

// MatchContours: segments, their embeddings and IoU, the length search, and the poses
// they give, judged by the contours' overlap.

namespace {

int Wrap(int i, int n) { return ((i % n) + n) % n; }

// A run of a contour's points: `count` from `start`, wrapping round a closed one.
struct Run {
  int contour = 0, start = 0, count = 0;
};

std::vector<Vector3d> Points(const std::vector<BreakContour>& cs, const Run& r) {
  const BreakContour& c = cs[std::size_t(r.contour)];
  std::vector<Vector3d> out;
  for (int i = 0; i < r.count; ++i) out.push_back(c.points[std::size_t(Wrap(r.start + i, int(c.size())))]);
  return out;
}

bool Fits(const BreakContour& c, const Run& r) {
  return r.count <= int(c.size()) && (c.closed || (r.start >= 0 && r.start + r.count <= int(c.size())));
}

// §3.2: cusps divide a contour; a segment lies between two.
bool CrossesCusp(const BreakContour& c, const Run& r) {
  for (int k : c.cusps) {
    const int off = c.closed ? Wrap(k - r.start, int(c.size())) : k - r.start;
    if (off > 0 && off < r.count - 1) return true;
  }
  return false;
}

struct Window {
  Run run;
  Eigen::MatrixXd embedding;
};

// Eq. 3.2 and §3.3.1: segments of l_min steps, from anchors T steps apart.
// With `embed`, each segment's LTSA embedding too (the IoU retrieval's).
std::vector<Window> Windows(const std::vector<BreakContour>& cs, const ContourMatchOptions& o, bool embed) {
  std::vector<Run> runs;
  for (int ci = 0; ci < int(cs.size()); ++ci) {
    const BreakContour& c = cs[std::size_t(ci)];
    const int n = int(c.size()), last = c.closed ? n : n - o.segment + 1;
    for (int s = 0; s < last && n >= o.segment; s += o.anchor_shift) {
      const Run r{ci, s, o.segment};
      if (!CrossesCusp(c, r)) runs.push_back(r);
    }
  }
  std::vector<Window> out(runs.size());
  tbb::parallel_for(std::size_t(0), runs.size(), [&](std::size_t k) {
    out[k].run = runs[k];
    if (embed) out[k].embedding = Ltsa(Points(cs, runs[k]), 2, o.ltsa_neighbours);
  });
  return out;
}

struct Candidate {
  Run a, b;
  bool reversed = false;
  double iou = 0;
};

SegmentIoU Compare(const std::vector<BreakContour>& ca, const Run& a, const std::vector<BreakContour>& cb, const Run& b,
                   int k) {
  return CompareEmbeddings(Ltsa(Points(ca, a), 2, k), Ltsa(Points(cb, b), 2, k));
}

// §3.5: lengthen both segments `extend` points at one end while the IoU grows, then at
// the other. A reversed B runs against A: A's end is B's start.
Candidate LengthSearch(const std::vector<BreakContour>& ca, const std::vector<BreakContour>& cb, Candidate c,
                       const ContourMatchOptions& o) {
  for (int end = 0; end < 2; ++end) {
    while (c.a.count + o.extend <= o.max_segment) {
      Candidate next = c;
      next.a.count += o.extend, next.b.count += o.extend;
      if (end == 1) next.a.start -= o.extend;
      if ((end == 1) != c.reversed) next.b.start -= o.extend;
      if (!Fits(ca[std::size_t(c.a.contour)], next.a) || !Fits(cb[std::size_t(c.b.contour)], next.b)) break;
      const SegmentIoU s = Compare(ca, next.a, cb, next.b, o.ltsa_neighbours);
      if (s.iou <= c.iou) break;
      next.iou = s.iou;
      c = next;
    }
  }
  return c;
}

// All of a shard's contour points, with what the skins say of each.
struct Flat {
  std::vector<Eigen::Vector3f> points;
  std::vector<Vector3d> inward, axis;
  std::vector<double> thickness;
  double step = 0;
};

Flat Flatten(const std::vector<BreakContour>& cs) {
  Flat f;
  double steps = 0;
  for (const auto& c : cs) {
    for (std::size_t i = 0; i < c.size(); ++i) {
      f.points.push_back(c.points[i].cast<float>());
      f.inward.push_back(c.inward[i]), f.axis.push_back(c.axis[i]), f.thickness.push_back(c.thickness[i]);
    }
    steps += c.step * double(c.size());
  }
  f.step = f.points.empty() ? 0 : steps / double(f.points.size());
  return f;
}

struct Pairs {
  std::vector<std::pair<int, int>> ab;
  double sq = 0;
  double weight = 0;  // sum of 1 - (d / reach)^2: a contour that closes counts whole
};

// A's points that the pose lays along B's contour within `reach`, the shards on opposite
// sides of it and the walls' axes agreeing.
Pairs Along(const Flat& a, const Flat& b, const KnnIndex& bi, const Rigid3d& t, double reach, double cos_axis) {
  Pairs p;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    std::uint32_t j;
    float d2;
    if (!bi.NearestWithin((t * a.points[i].cast<double>()).cast<float>(), float(reach * reach), &j, &d2)) continue;
    if ((t.linear() * a.inward[i]).dot(b.inward[j]) > -0.3) continue;
    if (std::abs((t.linear() * a.axis[i]).dot(b.axis[j])) < cos_axis) continue;
    p.ab.emplace_back(int(i), int(j));
    p.sq += d2;
    p.weight += 1 - d2 / (reach * reach);
  }
  return p;
}

// Kabsch (Umeyama, no scale) on the pairs, and on points a few steps into each shard so
// that a nearly straight run still fixes the roll about itself.
Rigid3d Fit(const Flat& a, const Flat& b, const Pairs& p, const Rigid3d& t) {
  const int n = int(p.ab.size());
  const double r = 5 * a.step;
  Eigen::Matrix3Xd src(3, 2 * n), dst(3, 2 * n);
  for (int k = 0; k < n; ++k) {
    const auto [i, j] = p.ab[std::size_t(k)];
    const Vector3d ai = t * a.points[std::size_t(i)].cast<double>(), bj = b.points[std::size_t(j)].cast<double>();
    src.col(k) = ai, dst.col(k) = bj;
    src.col(n + k) = ai + r * (t.linear() * a.inward[std::size_t(i)]), dst.col(n + k) = bj - r * b.inward[std::size_t(j)];
  }
  Rigid3d step = Rigid3d::Identity();
  step.matrix() = Eigen::umeyama(src, dst, false);
  return step.matrix().allFinite() ? step * t : t;
}

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

ContourPairMatch RefineAndMeasure(const Flat& fa, const Flat& fb, const KnnIndex& bi, const Rigid3d& start,
                                  const ContourMatchOptions& o, bool refine);

// The pose from a candidate's matched points, refined by ICP of the two contours (§3.7),
// then measured.
ContourPairMatch Pose(const std::vector<BreakContour>& ca, const std::vector<BreakContour>& cb, const Candidate& c,
                      const Flat& fa, const Flat& fb, const KnnIndex& bi, const ContourMatchOptions& o) {
  const BreakContour& A = ca[std::size_t(c.a.contour)];
  const BreakContour& B = cb[std::size_t(c.b.contour)];
  const double r = 5 * A.step;
  Eigen::Matrix3Xd src(3, 2 * c.a.count), dst(3, 2 * c.a.count);
  for (int i = 0; i < c.a.count; ++i) {
    const std::size_t ia = std::size_t(Wrap(c.a.start + i, int(A.size())));
    const std::size_t ib = std::size_t(Wrap(c.reversed ? c.b.start + c.b.count - 1 - i : c.b.start + i, int(B.size())));
    src.col(i) = A.points[ia], dst.col(i) = B.points[ib];
    src.col(c.a.count + i) = A.points[ia] + r * A.inward[ia], dst.col(c.a.count + i) = B.points[ib] - r * B.inward[ib];
  }
  Rigid3d start = Rigid3d::Identity();
  start.matrix() = Eigen::umeyama(src, dst, false);
  if (!start.matrix().allFinite()) return {};
  ContourPairMatch m = RefineAndMeasure(fa, fb, bi, start, o, true);
  m.iou = c.iou, m.segment_points = c.a.count;
  m.score = o.score == ContourScore::kIoU ? m.iou : m.overlap;
  return m;
}

ContourPairMatch RefineAndMeasure(const Flat& fa, const Flat& fb, const KnnIndex& bi, const Rigid3d& start,
                                  const ContourMatchOptions& o, bool refine) {
  ContourPairMatch m;
  m.b_from_a = start;
  const double reach = o.reach * fb.step, cos_axis = std::cos(o.axis_deg * M_PI / 180);
  for (int it = 0; it < (refine ? o.icp_iterations : 0); ++it) {
    const Pairs p = Along(fa, fb, bi, m.b_from_a, it < o.icp_iterations / 2 ? 3 * reach : reach, cos_axis);
    if (p.ab.size() < 6) break;
    m.b_from_a = Fit(fa, fb, p, m.b_from_a);
  }
  const Pairs p = Along(fa, fb, bi, m.b_from_a, reach, cos_axis);
  m.overlap = p.weight * fa.step;
  m.rms = p.ab.empty() ? 0 : std::sqrt(p.sq / double(p.ab.size()));
  std::vector<double> ta, tb;
  for (const auto& [i, j] : p.ab) ta.push_back(fa.thickness[std::size_t(i)]), tb.push_back(fb.thickness[std::size_t(j)]);
  const double xa = MedianOf(ta), xb = MedianOf(tb);
  m.thickness_ratio = std::max(xa, xb) > 0 ? std::min(xa, xb) / std::max(xa, xb) : 0;
  m.score = m.overlap;
  return m;
}

// The best segment pairs by IoU above tau, at most `count`, no two on the same stretch of
// both contours the same way round.
std::vector<Candidate> BestPairs(const std::vector<Window>& wa, const std::vector<Window>& wb,
                                 const std::vector<BreakContour>& ca, const ContourMatchOptions& o) {
  std::vector<Candidate> all(wa.size() * wb.size());
  tbb::parallel_for(std::size_t(0), wa.size(), [&](std::size_t i) {
    for (std::size_t j = 0; j < wb.size(); ++j) {
      const SegmentIoU s = CompareEmbeddings(wa[i].embedding, wb[j].embedding);
      all[i * wb.size() + j] = {wa[i].run, wb[j].run, s.reversed, s.iou};
    }
  });
  std::erase_if(all, [&](const Candidate& c) { return c.iou <= o.tau; });
  std::sort(all.begin(), all.end(), [](const Candidate& x, const Candidate& y) { return x.iou > y.iou; });
  std::vector<Candidate> out;
  for (const Candidate& c : all) {
    if (int(out.size()) >= o.candidates) break;
    bool near = false;
    for (const Candidate& d : out) {
      const int na = int(ca[std::size_t(c.a.contour)].size());
      near = near || (c.a.contour == d.a.contour && c.b.contour == d.b.contour && c.reversed == d.reversed &&
                      std::abs(Wrap(c.a.start - d.a.start + na / 2, na) - na / 2) < o.segment / 2);
    }
    if (!near) out.push_back(c);
  }
  return out;
}

// Per contour point, the signed bulges at three scales (ContourRetrieval::kProfile): into
// the shard and along the axis the tangent and the inward direction make.
using Bulges = std::array<float, 6>;
constexpr int kScales[3] = {4, 8, 16};

std::vector<Bulges> Profile(const BreakContour& c) {
  const int n = int(c.size());
  std::vector<Bulges> out(c.size());
  for (int i = 0; i < n; ++i) {
    auto at = [&](int j) { return c.points[std::size_t(c.closed ? Wrap(j, n) : std::clamp(j, 0, n - 1))]; };
    const Vector3d t = (at(i + 1) - at(i - 1)).normalized(), in = c.inward[std::size_t(i)];
    const Vector3d cross = t.cross(in);
    const Vector3d ax = cross.norm() > 1e-9 ? Vector3d(cross.normalized()) : Vector3d::Zero();
    for (int s = 0; s < 3; ++s) {
      const int k = kScales[s];
      const Vector3d d = c.points[std::size_t(i)] - 0.5 * (at(i - k) + at(i + k));
      out[std::size_t(i)][std::size_t(2 * s)] = float(d.dot(in) / (k * c.step));
      out[std::size_t(i)][std::size_t(2 * s + 1)] = float(d.dot(ax) / (k * c.step));
    }
  }
  return out;
}

// Mean squared difference of A's run against B's from b_start, B's inward bulge turned
// over, its axis too unless B runs against A (then the tangent turns over as well).
double ProfileCost(const std::vector<Bulges>& pa, int a_start, const std::vector<Bulges>& pb, int b_start, int count,
                   bool reversed) {
  const int na = int(pa.size()), nb = int(pb.size());
  const float ax = reversed ? 1.f : -1.f;
  double sum = 0;
  for (int i = 0; i < count; i += 2) {
    const Bulges& x = pa[std::size_t(Wrap(a_start + i, na))];
    const Bulges& y = pb[std::size_t(Wrap(reversed ? b_start + count - 1 - i : b_start + i, nb))];
    for (int s = 0; s < 3; ++s) {
      const float di = x[std::size_t(2 * s)] + y[std::size_t(2 * s)], da = x[std::size_t(2 * s + 1)] - ax * y[std::size_t(2 * s + 1)];
      sum += double(di * di + da * da);
    }
  }
  return sum / double((count + 1) / 2);
}

// ContourRetrieval::kProfile: A's segments against B's at every start, both ways round;
// the `candidates` cheapest, no two on the same stretch the same way round.
std::vector<Candidate> ProfilePairs(const std::vector<BreakContour>& ca, const std::vector<BreakContour>& cb,
                                    const std::vector<Window>& wa, const ContourMatchOptions& o) {
  std::vector<std::vector<Bulges>> pa, pb;
  for (const auto& c : ca) pa.push_back(Profile(c));
  for (const auto& c : cb) pb.push_back(Profile(c));
  std::vector<std::pair<double, Candidate>> all;
  for (const Window& w : wa)
    for (int cj = 0; cj < int(cb.size()); ++cj) {
      const BreakContour& B = cb[std::size_t(cj)];
      const int n = int(B.size()), last = B.closed ? n : n - w.run.count + 1;
      for (int s = 0; s < last; ++s)
        for (int rev = 0; rev < 2; ++rev) {
          const double cost = ProfileCost(pa[std::size_t(w.run.contour)], w.run.start, pb[std::size_t(cj)], s,
                                          w.run.count, rev != 0);
          all.push_back({cost, {w.run, {cj, s, w.run.count}, rev != 0, 0}});
        }
    }
  const std::size_t keep = std::min(all.size(), std::size_t(40 * o.candidates));
  std::partial_sort(all.begin(), all.begin() + long(keep), all.end(),
                    [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<Candidate> out;
  for (std::size_t k = 0; k < keep && int(out.size()) < o.candidates; ++k) {
    const Candidate& c = all[k].second;
    bool near = false;
    for (const Candidate& d : out) {
      const int na = int(ca[std::size_t(c.a.contour)].size()), nb = int(cb[std::size_t(c.b.contour)].size());
      near = near || (c.a.contour == d.a.contour && c.b.contour == d.b.contour && c.reversed == d.reversed &&
                      std::abs(Wrap(c.a.start - d.a.start + na / 2, na) - na / 2) < o.segment / 2 &&
                      std::abs(Wrap(c.b.start - d.b.start + nb / 2, nb) - nb / 2) < o.segment / 2);
    }
    if (!near) out.push_back(c);
  }
  return out;
}

}  // namespace

ContourPairMatch MeasureContours(const std::vector<BreakContour>& a, const std::vector<BreakContour>& b,
                                 const Rigid3d& b_from_a, const ContourMatchOptions& o, bool refine) {
  const Flat fa = Flatten(a), fb = Flatten(b);
  if (fa.points.empty() || fb.points.empty()) return {};
  const KnnIndex bi(fb.points);
  return RefineAndMeasure(fa, fb, bi, b_from_a, o, refine);
}

std::vector<ContourPairMatch> MatchContours(const std::vector<BreakContour>& ca, const std::vector<BreakContour>& cb,
                                            const ContourMatchOptions& o, int poses) {
  o.Check();
  if (ca.empty() || cb.empty()) return {};
  const bool iou = o.retrieval == ContourRetrieval::kIoU;
  const std::vector<Window> wa = Windows(ca, o, iou);
  std::vector<Candidate> cand;
  if (iou) {
    cand = BestPairs(wa, Windows(cb, o, true), ca, o);
  } else {
    cand = ProfilePairs(ca, cb, wa, o);
    tbb::parallel_for(std::size_t(0), cand.size(),
                      [&](std::size_t k) { cand[k].iou = Compare(ca, cand[k].a, cb, cand[k].b, o.ltsa_neighbours).iou; });
  }
  if (o.length_search)
    tbb::parallel_for(std::size_t(0), cand.size(), [&](std::size_t k) { cand[k] = LengthSearch(ca, cb, cand[k], o); });
  const Flat fa = Flatten(ca), fb = Flatten(cb);
  const KnnIndex bi(fb.points);
  std::vector<ContourPairMatch> found(cand.size());
  tbb::parallel_for(std::size_t(0), cand.size(), [&](std::size_t k) { found[k] = Pose(ca, cb, cand[k], fa, fb, bi, o); });
  std::sort(found.begin(), found.end(), [](const ContourPairMatch& x, const ContourPairMatch& y) { return x.score > y.score; });
  Vector3d centre = Vector3d::Zero();
  for (const auto& p : fa.points) centre += p.cast<double>();
  centre /= double(std::max<std::size_t>(1, fa.points.size()));
  std::vector<ContourPairMatch> out;
  for (const auto& m : found) {
    if (m.overlap <= 0 || !m.b_from_a.matrix().allFinite()) continue;
    bool seen = false;
    for (const auto& x : out) seen = seen || SamePose(x.b_from_a, m.b_from_a, centre, 3 * M_PI / 180, 2 * fa.step);
    if (!seen) out.push_back(m);
    if (int(out.size()) >= poses) break;
  }
  return out;
}

}  // namespace sherd
