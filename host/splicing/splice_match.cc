// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/splice_match.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <random>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"
#include "host/registration/icp.h"

namespace sherd {

const char* ToString(MatchKind k) { return k == MatchKind::kPpf ? "ppf" : k == MatchKind::kFpfh ? "fpfh" : "curvature"; }

MatchKind ParseMatchKind(const std::string& s) {
  if (s == "ppf") return MatchKind::kPpf;
  if (s == "fpfh") return MatchKind::kFpfh;
  if (s == "curvature") return MatchKind::kCurvature;
  throw InputError("unknown match kind '" + s + "' (ppf | fpfh | curvature)");
}

void MatchOptions::Check() const {
  SHERD_CHECK_INPUT(key_spacing >= 1 && feature_radius > key_spacing, "matching: need 1 <= key spacing < feature radius");
  SHERD_CHECK_INPUT(inlier > 0 && contact > 0, "matching: inlier and contact distances must be positive");
  SHERD_CHECK_INPUT(max_iterations >= 1 && hypotheses >= 1 && finalists >= 1, "matching: iterations, hypotheses and finalists must be >= 1");
  SHERD_CHECK_INPUT(normal_opposition_deg > 0 && normal_opposition_deg <= 90, "matching: normal opposition in (0, 90]");
  SHERD_CHECK_INPUT(min_contact_share >= 0 && min_contact_share <= 1, "matching: min contact share in [0, 1]");
  SHERD_CHECK_INPUT(max_penetration_share >= 0, "matching: max penetration share must be >= 0");
  SHERD_CHECK_INPUT(min_continuity_share >= 0, "matching: min continuity share must be >= 0");
  SHERD_CHECK_INPUT(max_rms_share > 0 && noise_rms_share >= 0 && noisy_rms_share >= 0 && noisy_rms_share <= 1,
                    "matching: RMS shares must be >= 0 (the filled tolerance's at most 1)");
  SHERD_CHECK_INPUT(continuity_weight >= 0, "matching: continuity weight must be >= 0");
  SHERD_CHECK_INPUT(ppf_coarsening >= 1, "matching: PPF coarsening must be >= 1");
  edges.Check();
}

namespace {

PointCloud Flipped(const PointCloud& c) {
  PointCloud f = c;
  for (auto& n : f.normals) n = -n;
  return f;
}

std::vector<std::vector<float>> FpfhRows(const PointCloud& keys, const KnnIndex& index, double radius) {
  const std::vector<Fpfh> h = ComputeFpfh(keys, index, radius);
  std::vector<std::vector<float>> rows;
  rows.reserve(h.size());
  for (const auto& x : h) rows.emplace_back(x.begin(), x.end());
  return rows;
}

// (k1, k2) at the point and averaged over the feature radius, in units of 1 / spacing.
// Turning the normal over turns (k1, k2) into (-k2, -k1).
std::vector<std::vector<float>> CurvatureRows(const AnalysedFragment& f, const PointCloud& keys, const KnnIndex& sample_index,
                                              double radius, bool flip) {
  std::vector<std::vector<float>> rows(keys.size());
  std::vector<std::uint32_t> nb;
  std::vector<float> d2;
  const float s = float(f.spacing_mm) * 10;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::uint32_t c = sample_index.Nearest(keys.positions[i]);
    sample_index.Radius(keys.positions[i], float(radius), &nb, &d2, false);
    float m1 = 0, m2 = 0;
    for (auto j : nb) m1 += f.k1[j], m2 += f.k2[j];
    m1 /= float(std::max<std::size_t>(1, nb.size())), m2 /= float(std::max<std::size_t>(1, nb.size()));
    float a = f.k1[c], b = f.k2[c];
    if (flip) std::swap(a, b), a = -a, b = -b, std::swap(m1, m2), m1 = -m1, m2 = -m2;
    rows[i] = {a * s, b * s, m1 * s, m2 * s};
  }
  return rows;
}

cv::Mat AsMat(const std::vector<std::vector<float>>& rows) {
  cv::Mat m(int(rows.size()), rows.empty() ? 1 : int(rows[0].size()), CV_32F);
  for (std::size_t i = 0; i < rows.size(); ++i) std::copy(rows[i].begin(), rows[i].end(), m.ptr<float>(int(i)));
  return m;
}

struct Tally {
  long contact = 0, inside = 0, continuous = 0, reversed = 0, unseen = 0;
  double sq = 0;
};

// `from` points moved by to_from_from against the other fragment's sample: which touch it
// facing it (only those flagged in `touching`, or all), which lie inside it.
// Touching: a fracture point within `near_mm` of a fracture point of the other and within `tolerance_mm` of its
// tangent plane (a point-to-point test would mostly measure the samples' spacing), facing
// the other way. Inside: more than `inside_mm` behind the nearest point's tangent plane
// (where that point is not on a rim of the other's sample: see FindRims).
Tally Meet(const PointCloud& from, const std::vector<std::uint8_t>* touching, const AnalysedFragment& other,
           const KnnIndex& to_index, const Rigid3d& to_from_from, double tolerance_mm, double near_mm, double inside_mm,
           double reach_mm, std::size_t stride = 1) {
  const PointCloud& to = other.sample;
  const std::vector<std::uint8_t>& to_fracture = other.fracture;
  const std::vector<std::uint8_t>& to_rim = other.rim;
  const float reach2 = float(reach_mm * reach_mm), near2 = float(near_mm * near_mm);
  const Eigen::Matrix3f r = to_from_from.linear().cast<float>();
  const Eigen::Vector3f t = to_from_from.translation().cast<float>();
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, (from.size() + stride - 1) / stride, 1024), Tally{},
      [&](const tbb::blocked_range<std::size_t>& range, Tally s) {
        for (std::size_t i = range.begin() * stride; i < std::min(from.size(), range.end() * stride); i += stride) {
          const Eigen::Vector3f p = r * from.positions[i] + t;
          float d2 = 0;
          std::uint32_t j = 0;
          if (!to_index.NearestWithin(p, reach2, &j, &d2)) continue;
          const float depth = -(p - to.positions[j]).dot(to.normals[j]);
          // Behind the tangent plane, and mostly straight behind it: beyond the edge of a
          // curved wall, its continuation dips behind the edge's tangent plane sideways.
          // Not behind the edge of a hole in the other's scan, though: the surface that
          // would have faced the point there was not seen, and a break face meeting an
          // unscanned one lies between the other's walls.
          const bool rim = !to_rim.empty() && to_rim[j];
          if (depth > float(inside_mm) && depth * depth > 0.5f * d2 && !rim) ++s.inside;
          if ((!touching || (*touching)[i]) && to_fracture[j] && d2 <= near2 && std::abs(depth) <= float(tolerance_mm) &&
              (r * from.normals[i]).dot(to.normals[j]) < -0.5f) {
            ++s.contact;
            s.sq += double(depth) * depth;
          }
        }
        return s;
      },
      [](Tally x, const Tally& y) {
        x.contact += y.contact, x.inside += y.inside, x.sq += y.sq;
        x.continuous += y.continuous, x.reversed += y.reversed, x.unseen += y.unseen;
        return x;
      });
}

PpfOptions PpfFor(const MatchOptions& o, double spacing) {
  PpfOptions p;
  const double g = o.ppf_coarsening;
  p.distance_step_mm = g * o.key_spacing * spacing;
  p.max_distance_mm = g * o.ppf_reach * spacing;
  p.poses = o.hypotheses;
  p.cluster_translation_mm = g * 2 * o.inlier * spacing;
  return p;
}

// Where an intact surface comes near the other's intact surface along the break, it should
// carry on the same way (outer wall into outer wall); a break matched the wrong way round
// -- a wall's strip turned over -- joins an outer wall to an inner one. With `to` given, a
// wall that meets none of the other's but runs into the edge of a hole in its scan counts
// as unseen: a piece on the rig's platter shows no wall on the side it rests on.
void Continuity(const PointCloud& from_intact, const PointCloud& to_intact, const KnnIndex* to_index,
                const Rigid3d& to_from_from, double radius_mm, Tally* t, std::size_t stride,
                const AnalysedFragment* to = nullptr, const KnnIndex* to_sample_index = nullptr) {
  if (!to_index || from_intact.empty()) return;
  const bool holes = to && to_sample_index && !to->rim.empty();
  const Eigen::Matrix3f r = to_from_from.linear().cast<float>();
  const Eigen::Vector3f tr = to_from_from.translation().cast<float>();
  const float r2 = float(radius_mm * radius_mm);
  for (std::size_t i = 0; i < from_intact.size(); i += stride) {
    float d2 = 0;
    std::uint32_t j = 0, k = 0;
    const Eigen::Vector3f p = r * from_intact.positions[i] + tr;
    // Most points lie far from the other fragment: with holes to look for, one query of
    // its whole sample tells those apart, and its nearest point, if intact, is the
    // nearest intact one.
    bool near_rim = false;
    const Eigen::Vector3f* other = nullptr;
    if (holes) {
      if (!to_sample_index->NearestWithin(p, r2, &k, &d2)) continue;
      near_rim = to->rim[k];
      if (!to->fracture[k]) other = &to->sample.normals[k];
    }
    if (!other) {
      if (!to_index->NearestWithin(p, r2, &j, &d2)) {
        t->unseen += near_rim;
        continue;
      }
      other = &to_intact.normals[j];
    }
    const float along = (r * from_intact.normals[i]).dot(*other);
    t->continuous += along > 0.5f, t->reversed += along < -0.5f;
  }
}

double Score(const Contact& c) { return c.contact_mm2 - 2 * c.penetration_mm2; }

// Choosing among poses, the wall that carries on across the break counts up to six times
// the break's contact: it lies along the break, so a true break bounds it (on the amphora
// in ten pieces, scanned, the walls carry on over up to 4.4 times the contact; on the
// sherd's, under once). A fragment laid on a wall finds wall beside wall all over: matched
// against an assembled vessel's open breaks (host/open_breaks), such poses scored thousands
// of mm^2 of "continuity" and beat the true pose whatever their penetration.
double WallBonus(double wall_mm2, double contact_mm2) { return std::min(wall_mm2, 6 * contact_mm2); }

struct Hypothesis {
  long inliers;
  Rigid3d t;
};

std::vector<Hypothesis> RansacHypotheses(const FragmentFeatures& fa, const FragmentFeatures& fb, const MatchOptions& o,
                                         double s, unsigned salt, long* correspondences) {
  // Correspondences both ways: each of A's keys to its nearest flipped descriptor of B,
  // and each of B's flipped keys to its nearest of A.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> corr;
  {
    const cv::Mat da = AsMat(fa.descriptor), db = AsMat(fb.flipped);
    std::vector<cv::DMatch> ab, ba;
    cv::BFMatcher matcher(cv::NORM_L2, false);
    matcher.match(da, db, ab);
    matcher.match(db, da, ba);
    for (const auto& x : ab) corr.emplace_back(std::uint32_t(x.queryIdx), std::uint32_t(x.trainIdx));
    for (const auto& x : ba) corr.emplace_back(std::uint32_t(x.trainIdx), std::uint32_t(x.queryIdx));
  }
  *correspondences = long(corr.size());
  const auto& pa = fa.keys.positions;
  const auto& na = fa.keys.normals;
  const auto& pb = fb.keys.positions;
  const auto& nb = fb.keys.normals;
  const float inlier2 = float(o.inlier * o.inlier * s * s);
  const float oppose = float(std::cos(o.normal_opposition_deg * M_PI / 180));
  auto count = [&](const Rigid3d& t) {
    const Eigen::Matrix3f r = t.linear().cast<float>();
    const Eigen::Vector3f tr = t.translation().cast<float>();
    long c = 0;
    for (const auto& [i, j] : corr) c += (r * pa[i] + tr - pb[j]).squaredNorm() <= inlier2 && (r * na[i]).dot(nb[j]) < -oppose;
    return c;
  };

  // RANSAC, keeping the best few distinct poses: a break between two faces of similar
  // shape can have a runner-up that only the contact test tells apart.
  std::vector<Hypothesis> best;
  const Eigen::Vector3d centre = Centroid(pa);
  auto offer = [&](long inliers, const Rigid3d& t) {
    for (auto& h : best)
      if (SamePose(h.t, t, centre, 5 * M_PI / 180, 3 * o.inlier * s)) {
        if (inliers > h.inliers) h = {inliers, t};
        return;
      }
    best.push_back({inliers, t});
    std::sort(best.begin(), best.end(), [](const Hypothesis& x, const Hypothesis& y) { return x.inliers > y.inliers; });
    if (int(best.size()) > o.hypotheses) best.pop_back();
  };
  std::mt19937 rng(o.seed + salt);
  std::uniform_int_distribution<std::size_t> pick(0, corr.size() - 1);
  const double min_edge = 3 * o.key_spacing * s;
  for (int it = 0; it < o.max_iterations; ++it) {
    const std::size_t k[3] = {pick(rng), pick(rng), pick(rng)};
    bool ok = true;
    for (int u = 0; ok && u < 3; ++u) {
      const auto [i0, j0] = corr[k[u]];
      const auto [i1, j1] = corr[k[(u + 1) % 3]];
      const float la = (pa[i0] - pa[i1]).norm(), lb = (pb[j0] - pb[j1]).norm();
      ok = la >= min_edge && lb >= min_edge && std::min(la, lb) >= 0.9f * std::max(la, lb);
    }
    if (!ok) continue;
    std::vector<Eigen::Vector3f> from, to;
    for (auto x : k) from.push_back(pa[corr[x].first]), to.push_back(pb[corr[x].second]);
    const Rigid3d t = FitRigid(from, to);
    const Eigen::Matrix3f r = t.linear().cast<float>();
    for (auto x : k) ok = ok && (r * na[corr[x].first]).dot(nb[corr[x].second]) < -oppose;
    if (!ok) continue;
    const long c = count(t);
    if (c >= 4) offer(c, t);
  }
  return best;
}

}  // namespace

std::vector<double> KMeansRetrievalScores(const std::vector<AnalysedFragment>& fragments, int words) {
  const std::size_t n = fragments.size();
  std::vector<double> scores(n * n, 0);
  std::vector<cv::Vec2f> all;
  for (const auto& f : fragments)
    for (std::size_t i = 0; i < f.sample.size(); i += 4)
      if (f.fracture[i]) all.emplace_back(f.k1[i] * float(f.spacing_mm), f.k2[i] * float(f.spacing_mm));
  if (int(all.size()) < 4 * words) return scores;
  cv::Mat data(int(all.size()), 2, CV_32F, all.data()), labels, centres;
  cv::setRNGSeed(1);
  cv::kmeans(data, words, labels, cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4), 2,
             cv::KMEANS_PP_CENTERS, centres);
  auto word = [&](float a, float b) {
    int best = 0;
    float bd = 1e30f;
    for (int w = 0; w < words; ++w) {
      const float d = (centres.at<float>(w, 0) - a) * (centres.at<float>(w, 0) - a) + (centres.at<float>(w, 1) - b) * (centres.at<float>(w, 1) - b);
      if (d < bd) bd = d, best = w;
    }
    return best;
  };
  std::vector<std::vector<double>> hist(n, std::vector<double>(std::size_t(words), 0)), flipped = hist;
  for (std::size_t k = 0; k < n; ++k) {
    const auto& f = fragments[k];
    double total = 0;
    for (std::size_t i = 0; i < f.sample.size(); ++i) {
      if (!f.fracture[i]) continue;
      const float a = f.k1[i] * float(f.spacing_mm), b = f.k2[i] * float(f.spacing_mm);
      hist[k][std::size_t(word(a, b))] += 1, flipped[k][std::size_t(word(-b, -a))] += 1, total += 1;
    }
    for (int w = 0; w < words && total > 0; ++w) hist[k][std::size_t(w)] /= total, flipped[k][std::size_t(w)] /= total;
  }
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = 0; b < n; ++b) {
      if (a == b) continue;
      double s = 0;
      for (int w = 0; w < words; ++w) s += std::min(hist[a][std::size_t(w)], flipped[b][std::size_t(w)]);
      scores[a * n + b] = s;
    }
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) scores[a * n + b] = scores[b * n + a] = 0.5 * (scores[a * n + b] + scores[b * n + a]);
  return scores;
}

FragmentFeatures DescribeFragment(const AnalysedFragment& f, const MatchOptions& o) {
  o.Check();
  FragmentFeatures out;
  const double s = f.spacing_mm;
  for (std::size_t i = 0; i < f.sample.size(); ++i) {
    PointCloud& part = f.fracture[i] ? *out.fracture_points : *out.intact_points;
    part.positions.push_back(f.sample.positions[i]);
    part.normals.push_back(f.sample.normals[i]);
  }
  out.sample_index = std::make_unique<KnnIndex>(f.sample.positions);
  if (!out.fracture().empty()) out.fracture_index = std::make_unique<KnnIndex>(out.fracture_points->positions);
  if (!out.intact().empty()) out.intact_index = std::make_unique<KnnIndex>(out.intact_points->positions);
  {
    // Dense fracture points: each input point takes the label of its nearest sample point,
    // and its normal from the mesh, or its own from the file, or from that sample point. A
    // rough break turns within the sample's spacing: the sample point's normal, fitted over
    // 16 neighbours, would tilt every dense point's tangent plane and bias the final fit
    // (ten pieces of scanner-like clouds: 0.20 mm mean splicing error with it, 0.02 mm without).
    // A mesh coarser than the sample (a decimated scan) is better stood for by the sample,
    // which lies on its triangles, than by its few vertices.
    const bool coarse = !f.mesh.empty() && f.mesh.vertices.size() < f.sample.size();
    TriangleMesh mesh = coarse ? TriangleMesh() : f.mesh;
    if (!mesh.empty()) mesh.ComputeVertexNormals();
    const std::vector<Eigen::Vector3f>& pos = coarse ? f.sample.positions : mesh.empty() ? f.input.positions : mesh.vertices;
    for (std::size_t i = 0; i < pos.size(); ++i) {
      const std::uint32_t j = out.sample_index->Nearest(pos[i]);
      if (!f.fracture[j]) continue;
      Eigen::Vector3f n = coarse                 ? f.sample.normals[i]
                          : !mesh.empty()        ? mesh.normals[i]
                          : f.input.HasNormals() ? f.input.normals[i]
                                                 : f.sample.normals[j];
      if (n.dot(f.sample.normals[j]) < 0) n = -n;
      out.dense_points->positions.push_back(pos[i]);
      out.dense_points->normals.push_back(n.normalized());
    }
    if (!out.dense().empty()) out.dense_index = std::make_unique<KnnIndex>(out.dense_points->positions);
  }
  if (o.use_edges) out.edges = FindBreakEdges(f, *out.sample_index, o.edges);
  out.keys = SampleOnePerCell(out.fracture(), o.key_spacing * s);
  out.flipped_keys = Flipped(out.keys);
  if (out.keys.size() < 10) return out;  // nothing to match with
  if (o.kind == MatchKind::kPpf) {
    // Uncoarsened, PPF votes with the keys themselves.
    const bool coarse = o.ppf_coarsening > 1;
    const PointCloud ppf_keys = coarse ? SampleOnePerCell(out.fracture(), o.ppf_coarsening * o.key_spacing * s) : PointCloud();
    out.ppf_coarse = coarse;
    if (coarse) out.coarse_flipped_keys = Flipped(ppf_keys);
    out.ppf = std::make_unique<PpfModel>(coarse ? ppf_keys : out.keys, PpfFor(o, s));
  } else if (o.kind == MatchKind::kFpfh) {
    const KnnIndex ki(out.keys.positions);
    out.descriptor = FpfhRows(out.keys, ki, o.feature_radius * s);
    out.flipped = FpfhRows(out.flipped_keys, ki, o.feature_radius * s);
  } else {
    out.descriptor = CurvatureRows(f, out.keys, *out.sample_index, o.feature_radius * s, false);
    out.flipped = CurvatureRows(f, out.keys, *out.sample_index, o.feature_radius * s, true);
  }
  return out;
}

namespace {

double PpfCoarseningFor(const AnalysedFragment& f, const MatchOptions& o) {
  if (o.max_ppf_keys <= 0) return 1;
  // Keys: about one per key cell of the fracture's surface.
  const double keys = double(std::count(f.fracture.begin(), f.fracture.end(), 1)) / (o.key_spacing * o.key_spacing);
  return std::max(1.0, std::sqrt(keys / double(o.max_ppf_keys)));
}

}  // namespace

double PpfCoarsening(const std::vector<AnalysedFragment>& fragments, const MatchOptions& o) {
  double g = 1;
  for (const auto& f : fragments) g = std::max(g, PpfCoarseningFor(f, o));
  return g;
}

MatchOptions WithPpfBudget(const MatchOptions& o, const AnalysedFragment& f) {
  MatchOptions out = o;
  out.ppf_coarsening = std::max(o.ppf_coarsening, PpfCoarseningFor(f, o));
  return out;
}

Contact MeasureContact(const AnalysedFragment& a, const FragmentFeatures& fa, const AnalysedFragment& b,
                       const FragmentFeatures& fb, const Rigid3d& b_from_a, double contact_mm, int stride) {
  const double s = std::max(a.spacing_mm, b.spacing_mm);
  const std::size_t k = std::size_t(std::max(1, stride));
  Tally ab = Meet(a.sample, &a.fracture, b, *fb.sample_index, b_from_a, contact_mm, 1.5 * s, s, 4 * s, k);
  Tally ba = Meet(b.sample, &b.fracture, a, *fa.sample_index, b_from_a.inverse(), contact_mm, 1.5 * s, s, 4 * s, k);
  Continuity(fa.intact(), fb.intact(), fb.intact_index.get(), b_from_a, 6 * s, &ab, k, &b, fb.sample_index.get());
  Continuity(fb.intact(), fa.intact(), fa.intact_index.get(), b_from_a.inverse(), 6 * s, &ba, k, &a,
             fa.sample_index.get());
  Contact c;
  // Each point stands for stride cells of the sample.
  const double cell_a = double(k) * a.spacing_mm * a.spacing_mm, cell_b = double(k) * b.spacing_mm * b.spacing_mm;
  // Both sides of the contact counted, halved: the area does not depend on which is A.
  c.contact_mm2 = 0.5 * (double(ab.contact) * cell_a + double(ba.contact) * cell_b);
  c.penetration_mm2 = double(ab.inside) * cell_a + double(ba.inside) * cell_b;
  c.continuous_mm2 = 0.5 * (double(ab.continuous) * cell_a + double(ba.continuous) * cell_b);
  c.reversed_mm2 = 0.5 * (double(ab.reversed) * cell_a + double(ba.reversed) * cell_b);
  c.unseen_mm2 = 0.5 * (double(ab.unseen) * cell_a + double(ba.unseen) * cell_b);
  const long n = ab.contact + ba.contact;
  c.rms_mm = n ? std::sqrt((ab.sq + ba.sq) / double(n)) : 0;
  return c;
}

bool Credible(const Contact& c, const AnalysedFragment& a, const FragmentFeatures& fa, const AnalysedFragment& b,
              const FragmentFeatures& fb, const MatchOptions& o) {
  const double s = std::max(a.spacing_mm, b.spacing_mm);
  // Continuity is asked only of fragments with intact surface to carry on (not one that is
  // all fracture, such as a shell thinner than the sampling).
  const bool walls = a.segmented && b.segmented && fa.intact_index && fb.intact_index;
  // A true break closes to within the surfaces' own noise, so its contact residual is well
  // under that of a pose that merely grazes, whose residuals fill the tolerance evenly
  // (RMS = tolerance / sqrt 3).
  const double graze = o.contact * s / std::sqrt(3.0);
  const double spread = std::sqrt(0.5 * (a.noise_mm * a.noise_mm + b.noise_mm * b.noise_mm));
  const bool closes =
      c.rms_mm <= std::max(o.max_rms_share * graze, std::min(o.noisy_rms_share * graze, o.noise_rms_share * spread));
  return closes && c.contact_mm2 >= o.min_contact_share * std::min(a.fracture_area_mm2, b.fracture_area_mm2) &&
         c.reversed_mm2 <= c.continuous_mm2 + 10 * s * s &&
         (!walls || c.continuous_mm2 + c.unseen_mm2 >= o.min_continuity_share * c.contact_mm2) &&
         c.penetration_mm2 <= o.max_penetration_share * c.contact_mm2 && Score(c) > 0;
}

namespace {

struct Candidate {
  Rigid3d t;
  double coarse = 0;
  long votes = 0;
};

}  // namespace

PairMatch MatchPair(const AnalysedFragment& a, const FragmentFeatures& fa, const AnalysedFragment& b,
                    const FragmentFeatures& fb, const MatchOptions& o, const std::vector<Rigid3d>& proposals) {
  o.Check();
  PairMatch m;
  m.kind = o.kind;
  if (fa.keys.size() < 10 || fb.keys.size() < 10) return m;
  const double s = std::max(a.spacing_mm, b.spacing_mm);
  std::vector<Hypothesis> best;
  if (!o.descriptors) {
    // The caller's proposals (and the edges') only.
  } else if (o.kind == MatchKind::kPpf) {
    // Both ways round (A as the model in B, and B in A): the votes depend on which side's
    // points are the references, and a break one way misses is often found the other.
    for (const auto& v : fa.ppf->Match(fb.ppf_scene())) best.push_back({long(v.votes), v.scene_from_model});
    for (const auto& v : fb.ppf->Match(fa.ppf_scene())) best.push_back({long(v.votes), v.scene_from_model.inverse()});
    std::sort(best.begin(), best.end(), [](const Hypothesis& x, const Hypothesis& y) { return x.inliers > y.inliers; });
    if (best.size() > std::size_t(o.hypotheses) + 2) best.resize(std::size_t(o.hypotheses) + 2);
  } else {
    best = RansacHypotheses(fa, fb, o, s, unsigned(a.sample.size()) * 7919u + unsigned(b.sample.size()), &m.correspondences);
  }
  if (o.use_edges)
    for (const auto& p : MatchBreakEdges(fa.edges, fb.edges, s, o.edges)) best.push_back({p.support, p.b_from_a});
  for (const auto& t : proposals) best.push_back({0, t});
  if (best.empty()) return m;

  // Each pose: ICP of A's fracture keys onto B's fracture points, and a quick score of how
  // the keys then meet B. Each contact weighs 1 - (d / tolerance)^2: a true break closes
  // to within the surfaces' noise (weights near 1), a pose that merely grazes fills the
  // tolerance evenly (2/3 on average). The walls carrying on across the break count too:
  // two walls nested face to face, or a strip turned end to end, touch as well as a
  // break does, but their walls do not carry on.
  IcpOptions icp;
  icp.kernel_scale_mm = s;
  icp.max_iterations = 25;
  icp.max_normal_angle_deg = 60;
  icp.convergence_mm = 1e-4 * s;  // in spacings: the data may be in any units
  const double tol = o.contact * s, cell = o.key_spacing * o.key_spacing * s * s;
  std::vector<Candidate> cand;
  for (const auto& h : best) {
    icp.max_correspondence_mm = 2 * o.inlier * s;
    const IcpResult wide = AlignPointToPlane(fa.keys, fb.fracture(), *fb.fracture_index, h.t, icp);
    if (!wide.ok()) continue;  // the pose lost touch with B
    icp.max_correspondence_mm = o.inlier * s;
    const IcpResult close = AlignPointToPlane(fa.keys, fb.fracture(), *fb.fracture_index, wide.target_from_source, icp);
    if (!close.ok()) continue;
    const Rigid3d t = close.target_from_source;
    const Tally ab = Meet(fa.keys, nullptr, b, *fb.sample_index, t, tol, 1.5 * s, s, 4 * s);
    Tally walls;
    const std::size_t stride = 4;
    Continuity(fa.intact(), fb.intact(), fb.intact_index.get(), t, 6 * s, &walls, stride);
    const double contact_mm2 = double(ab.contact) * cell;
    const double score = contact_mm2 - (ab.sq / (tol * tol) + 2 * double(ab.inside)) * cell +
                         o.continuity_weight *
                             WallBonus(double(walls.continuous - walls.reversed) * double(stride) * s * s, contact_mm2);
    cand.push_back({t, score, h.inliers});
  }
  if (cand.empty()) return m;
  std::sort(cand.begin(), cand.end(), [](const Candidate& x, const Candidate& y) { return x.coarse > y.coarse; });

  // The few best distinct poses are refined on every fracture point and judged in full,
  // credible before not, then by score and continuity.
  const Eigen::Vector3d centre = Centroid(fa.keys.positions);
  std::vector<Rigid3d> tried;
  double chosen = 0;
  for (const Candidate& c : cand) {
    if (int(tried.size()) >= o.finalists) break;
    bool seen = false;
    for (const auto& t : tried) seen = seen || SamePose(t, c.t, centre, 3 * M_PI / 180, 2 * s);
    if (seen) continue;
    tried.push_back(c.t);
    // Tighter: the two sides of a break are one surface, so the last pairs are close.
    // Half the iterations, and the contact on every fourth point: the winner is refined
    // and measured again in full. Where too few pairs are that close, the pose stays.
    icp.max_correspondence_mm = 1.5 * s;
    icp.max_iterations = 15;
    const IcpResult tight = AlignPointToPlane(fa.fracture(), fb.fracture(), *fb.fracture_index, c.t, icp);
    const Rigid3d t = tight.ok() ? tight.target_from_source : c.t;
    const Contact contact = MeasureContact(a, fa, b, fb, t, tol, 4);
    const bool credible = Credible(contact, a, fa, b, fb, o);
    const double judge = Score(contact) + o.continuity_weight * WallBonus(contact.continuous_mm2 - contact.reversed_mm2,
                                                                          contact.contact_mm2);
    if (tried.size() == 1 || (credible && !m.credible) || (credible == m.credible && judge > chosen)) {
      m.b_from_a = t, m.inliers = c.votes, m.credible = credible, chosen = judge;
    }
  }
  icp.max_correspondence_mm = 1.5 * s;
  icp.max_iterations = 30;
  const IcpResult full = AlignPointToPlane(fa.fracture(), fb.fracture(), *fb.fracture_index, m.b_from_a, icp);
  if (full.ok()) {
    m.b_from_a = full.target_from_source;
    // Last, against B's own dense points, so the sample's spacing does not limit the pose.
    icp.max_correspondence_mm = s;
    icp.kernel_scale_mm = 0.3 * s;
    if (fb.dense_index) {
      const IcpResult dense = AlignPointToPlane(fa.fracture(), fb.dense(), *fb.dense_index, m.b_from_a, icp);
      if (dense.ok()) m.b_from_a = dense.target_from_source;
    }
  }
  m.contact = MeasureContact(a, fa, b, fb, m.b_from_a, tol);
  m.score = Score(m.contact);
  m.credible = Credible(m.contact, a, fa, b, fb, o);
  return m;
}

}  // namespace sherd
