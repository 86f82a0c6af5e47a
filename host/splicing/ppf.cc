// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/splicing/ppf.h"

#include <algorithm>
#include <cmath>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "common/base/error.h"
#include "common/geometry/knn.h"

namespace sherd {

void PpfOptions::Check() const {
  SHERD_CHECK_INPUT(distance_step_mm > 0 && max_distance_mm > distance_step_mm, "PPF: need 0 < distance step < max distance");
  SHERD_CHECK_INPUT(angle_step_deg > 0 && angle_step_deg <= 45, "PPF: angle step in (0, 45]");
  SHERD_CHECK_INPUT(reference_stride >= 1 && poses >= 1, "PPF: stride and poses must be >= 1");
  SHERD_CHECK_INPUT(max_key_share > 0, "PPF: max_key_share must be > 0");
}

namespace {

// The motion taking point p to the origin and its normal n onto +x.
Rigid3d ToLocal(const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  const Eigen::Vector3d nd = n.cast<double>().normalized();
  Rigid3d t = Rigid3d::Identity();
  t.linear() = Eigen::Quaterniond::FromTwoVectors(nd, Eigen::Vector3d::UnitX()).toRotationMatrix();
  t.translation() = -(t.linear() * p.cast<double>());
  return t;
}

// The quantised feature; false if the pair is degenerate or too far apart.
bool Feature(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2, const Eigen::Vector3f& n2,
             const PpfOptions& o, std::uint32_t* key) {
  const Eigen::Vector3f d = p2 - p1;
  const float len = d.norm();
  if (len < 1e-6f || len > float(o.max_distance_mm)) return false;
  const Eigen::Vector3f u = d / len;
  auto angle = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return std::acos(std::clamp(a.dot(b), -1.0f, 1.0f)); };
  const float step = float(o.angle_step_deg * M_PI / 180);
  const std::uint32_t bins = std::uint32_t(std::ceil(M_PI / step)) + 1;
  const std::uint32_t f0 = std::uint32_t(len / float(o.distance_step_mm));
  const std::uint32_t f1 = std::uint32_t(angle(n1, u) / step), f2 = std::uint32_t(angle(n2, u) / step),
                      f3 = std::uint32_t(angle(n1, n2) / step);
  *key = ((f0 * bins + f1) * bins + f2) * bins + f3;
  return true;
}

// Angle about +x of a point already in the local frame of the pair's first point.
float Alpha(const Rigid3d& local, const Eigen::Vector3f& p2) {
  const Eigen::Vector3d q = local * p2.cast<double>();
  return float(std::atan2(q.z(), q.y()));
}

struct Entry {
  std::uint32_t key, point;
  float alpha;
};

// Drops the keys of a table sorted by key that more than `cap` pairs share. Such a key is
// one the whole surface has (on a smooth shell, the pairs whose normals are parallel and
// square to the line between them): its votes spread over every model point, raising the
// accumulator's floor and not its peak, while each scene pair with it reads the whole run.
// On a real bottle's smooth shell they were 94 % of the matching time.
std::size_t DropCommonKeys(std::vector<Entry>* table, std::size_t cap) {
  std::vector<Entry>& t = *table;
  std::size_t kept = 0;  // compacted in place: the table can hold millions of entries
  for (std::size_t b = 0, e = 0; b < t.size(); b = e) {
    while (e < t.size() && t[e].key == t[b].key) ++e;
    if (e - b > cap) continue;
    std::copy(t.begin() + long(b), t.begin() + long(e), t.begin() + long(kept));
    kept += e - b;
  }
  const std::size_t dropped = t.size() - kept;
  t.resize(kept);
  return dropped;
}

}  // namespace

PpfModel::PpfModel(const PointCloud& model, const PpfOptions& o) : model_(model), options_(o) {
  o.Check();
  SHERD_CHECK_INPUT(model.HasNormals(), "PPF: the model needs normals");
  std::vector<Entry> table;
  const KnnIndex index(model_.positions);
  std::vector<std::uint32_t> nb;
  std::vector<float> d2;
  for (std::uint32_t i = 0; i < model_.size(); ++i) {
    const Rigid3d local = ToLocal(model_.positions[i], model_.normals[i]);
    index.Radius(model_.positions[i], float(o.max_distance_mm), &nb, &d2, false);
    for (auto j : nb) {
      std::uint32_t key = 0;
      if (j == i || !Feature(model_.positions[i], model_.normals[i], model_.positions[j], model_.normals[j], o, &key)) continue;
      table.push_back({key, i, Alpha(local, model_.positions[j])});
    }
  }
  std::sort(table.begin(), table.end(), [](const Entry& a, const Entry& b) { return a.key < b.key; });
  dropped_ = DropCommonKeys(&table, std::size_t(std::ceil(o.max_key_share * double(model_.size()))));
  const std::uint32_t keys = table.empty() ? 0 : table.back().key + 1;
  first_.assign(std::size_t(keys) + 1, 0);
  for (const Entry& e : table) ++first_[std::size_t(e.key) + 1];
  for (std::size_t k = 1; k < first_.size(); ++k) first_[k] += first_[k - 1];
  // The voting loop reads only these two, in runs: 8 bytes an entry instead of 12.
  point_.reserve(table.size());
  alpha_.reserve(table.size());
  for (const Entry& e : table) point_.push_back(e.point), alpha_.push_back(e.alpha);
}

// One thread's accumulator over (model point, alpha bin), reused reference after
// reference: only the cells a reference touched are cleared and searched, not all model
// points x bins of them. And the buffers of its neighbour query.
struct PpfModel::Accumulator {
  std::vector<std::uint32_t> votes;  // whole counts: an integer add, not a float one
  std::vector<std::uint32_t> touched;
  std::vector<std::uint32_t> nb;
  std::vector<float> d2;
};

bool PpfModel::Vote(const PointCloud& scene, const KnnIndex& index, std::uint32_t r, Accumulator* acc,
                    PoseVote* out) const {
  const PpfOptions& o = options_;
  const int alpha_bins = int(std::ceil(360 / o.angle_step_deg));
  const double alpha_step = 2 * M_PI / alpha_bins;
  if (acc->votes.empty()) acc->votes.assign(model_.size() * std::size_t(alpha_bins), 0);
  const Rigid3d local = ToLocal(scene.positions[r], scene.normals[r]);
  index.Radius(scene.positions[r], float(o.max_distance_mm), &acc->nb, &acc->d2, false);
  for (auto j : acc->nb) {
    std::uint32_t key = 0;
    if (j == r || !Feature(scene.positions[r], scene.normals[r], scene.positions[j], scene.normals[j], o, &key)) continue;
    if (std::size_t(key) + 1 >= first_.size()) continue;
    const float alpha_s = Alpha(local, scene.positions[j]);
    for (std::uint32_t e = first_[key]; e < first_[std::size_t(key) + 1]; ++e) {
      // The difference of two angles in [-pi, pi], wrapped into [0, 2 pi) by adding or
      // taking 2 pi: exactly a - 2 pi floor(a / 2 pi) for every float difference, without
      // the library call floor is on a baseline x86-64 (a sixth of the matching time).
      double a = double(alpha_s - alpha_[e]);
      if (a < 0) a += 2 * M_PI;
      if (a < 0) a += 2 * M_PI;
      if (a >= 2 * M_PI) a -= 2 * M_PI;
      const int bin = std::min(alpha_bins - 1, int(a / alpha_step));
      const std::uint32_t cell = point_[e] * std::uint32_t(alpha_bins) + std::uint32_t(bin);
      if (acc->votes[cell]++ == 0) acc->touched.push_back(cell);
    }
  }
  // The peak, the lowest cell among equals (as a full sweep would find it).
  std::uint32_t k = 0;
  std::uint32_t best = 0;
  for (auto cell : acc->touched) {
    const std::uint32_t v = acc->votes[cell];
    if (v > best || (v == best && cell < k)) best = v, k = cell;
    acc->votes[cell] = 0;
  }
  acc->touched.clear();
  if (best < 3) return false;
  const std::uint32_t m = k / std::uint32_t(alpha_bins);
  const double alpha = (double(k % std::uint32_t(alpha_bins)) + 0.5) * alpha_step;
  // scene_from_model = local_s^-1 * Rx(alpha) * local_m
  const Rigid3d rx(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  *out = {local.inverse() * rx * ToLocal(model_.positions[m], model_.normals[m]), double(best)};
  return true;
}

std::vector<PoseVote> PpfModel::Match(const PointCloud& scene) const {
  SHERD_CHECK_INPUT(scene.HasNormals(), "PPF: the scene needs normals");
  std::vector<PoseVote> raw;
  if (scene.empty() || model_.empty()) return raw;
  const PpfOptions& o = options_;
  const KnnIndex index(scene.positions);
  const std::size_t stride = std::size_t(o.reference_stride), refs = (scene.size() + stride - 1) / stride;
  // In parallel, each reference's peak into its own slot: the same votes in the same order
  // as one thread gives.
  std::vector<PoseVote> peak(refs);
  std::vector<char> found(refs, 0);
  tbb::enumerable_thread_specific<Accumulator> accumulators;
  tbb::parallel_for(std::size_t(0), refs, [&](std::size_t i) {
    found[i] = Vote(scene, index, std::uint32_t(i * stride), &accumulators.local(), &peak[i]);
  });
  for (std::size_t i = 0; i < refs; ++i)
    if (found[i]) raw.push_back(peak[i]);
  // Cluster: greedily, strongest first; a cluster's votes are its members' sum.
  std::sort(raw.begin(), raw.end(), [](const PoseVote& a, const PoseVote& b) { return a.votes > b.votes; });
  const Eigen::Vector3d centre = Centroid(model_.positions);
  std::vector<PoseVote> clusters;
  for (const auto& p : raw) {
    bool joined = false;
    for (auto& c : clusters)
      if (SamePose(c.scene_from_model, p.scene_from_model, centre, o.cluster_rotation_deg * M_PI / 180,
                   o.cluster_translation_mm)) {
        c.votes += p.votes;
        joined = true;
        break;
      }
    if (!joined) clusters.push_back(p);
  }
  std::sort(clusters.begin(), clusters.end(), [](const PoseVote& a, const PoseVote& b) { return a.votes > b.votes; });
  if (int(clusters.size()) > o.poses) clusters.resize(std::size_t(o.poses));
  return clusters;
}

}  // namespace sherd
