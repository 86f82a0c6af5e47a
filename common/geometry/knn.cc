// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/geometry/knn.h"

#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <nanoflann.hpp>

#include "common/base/error.h"

namespace sherd {

namespace {
struct Adaptor {
  const std::vector<Eigen::Vector3f>* pts;
  std::size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)[i][static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using Tree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3, std::uint32_t>;

// Result sets for nanoflann that start from a bound (its own start unbounded) and carry
// over from one tree to the next, translating a tree's indices (`ids`, or none) to the
// whole set's as they come.
struct BoundedNearest {
  float worst;
  const std::vector<std::uint32_t>* ids = nullptr;
  std::uint32_t local = 0;
  const std::vector<std::uint32_t>* local_ids = nullptr;  // translated once, at the end
  bool found = false;
  std::size_t size() const { return found ? 1 : 0; }
  bool full() const { return true; }
  float worstDist() const { return worst; }
  bool addPoint(float d2, std::uint32_t i) {
    if (d2 < worst) worst = d2, local = i, local_ids = ids, found = true;
    return true;
  }
  std::uint32_t index() const { return local_ids ? (*local_ids)[local] : local; }
};

struct BoundedKnn {
  std::size_t k;
  float bound;
  std::vector<std::uint32_t>* idx;
  std::vector<float>* d2;
  const std::vector<std::uint32_t>* ids = nullptr;
  std::size_t size() const { return idx->size(); }
  bool full() const { return idx->size() == k; }
  float worstDist() const { return full() ? d2->back() : bound; }
  bool addPoint(float d, std::uint32_t i) {
    if (d >= worstDist()) return true;
    if (full()) idx->pop_back(), d2->pop_back();
    const auto at = std::upper_bound(d2->begin(), d2->end(), d) - d2->begin();
    d2->insert(d2->begin() + at, d);
    idx->insert(idx->begin() + at, ids ? (*ids)[i] : i);
    return true;
  }
};

// Every point strictly within a radius, in no order.
struct WithinRadius {
  float r2;
  std::vector<std::pair<float, std::uint32_t>>* hits;  // squared distance, index
  const std::vector<std::uint32_t>* ids = nullptr;
  std::size_t size() const { return hits->size(); }
  bool full() const { return true; }
  float worstDist() const { return r2; }
  bool addPoint(float d, std::uint32_t i) {
    if (d < r2) hits->emplace_back(d, ids ? (*ids)[i] : i);
    return true;
  }
};

// Above this many points the set is split at the median of its longest side into two
// trees built at once: nanoflann builds one tree on one thread, and the build is much of
// the cost of an ICP or a normal estimate on a large cloud. A query searches its own side
// first; the other side's tree is then searched only within the distance already found,
// which usually ends at its root.
constexpr std::size_t kSplitAt = 65536;
}  // namespace

struct KnnIndex::Impl {
  struct Part {
    std::vector<Eigen::Vector3f> own;  // a copy of this part's points, in the tree's order
    std::vector<std::uint32_t> ids;    // their indices in the whole set
    Adaptor adaptor;
    std::unique_ptr<Tree> tree;
    // The copy is put in the order the tree keeps its points (vAcc), which then becomes
    // the identity: a leaf's points are read from consecutive memory, not from wherever
    // the input had them.
    void Build(int leaf) {
      adaptor.pts = &own;
      tree =
          std::make_unique<Tree>(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(static_cast<std::size_t>(leaf)));
      tree->buildIndex();
      auto& order = tree->vAcc;
      std::vector<Eigen::Vector3f> in_order(own.size());
      std::vector<std::uint32_t> ids_in_order(own.size());
      for (std::size_t i = 0; i < order.size(); ++i) {
        in_order[i] = own[order[i]];
        ids_in_order[i] = ids[order[i]];
        order[i] = std::uint32_t(i);
      }
      own.swap(in_order);
      ids.swap(ids_in_order);
    }
  };
  const std::vector<Eigen::Vector3f>* points;
  std::vector<Part> parts;
  int axis = 0;
  float split = 0;

  Impl(const std::vector<Eigen::Vector3f>& p, int leaf) : points(&p) {
    if (p.size() < kSplitAt) {
      parts.resize(1);
      parts[0].own = p;
      parts[0].ids.resize(p.size());
      std::iota(parts[0].ids.begin(), parts[0].ids.end(), 0u);
      parts[0].Build(leaf);
      return;
    }
    Eigen::Vector3f lo = p[0], hi = p[0];
    for (const auto& q : p) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    (hi - lo).maxCoeff(&axis);
    std::vector<float> along(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) along[i] = p[i][axis];
    const auto mid = along.begin() + std::ptrdiff_t(along.size() / 2);
    std::nth_element(along.begin(), mid, along.end());
    split = *mid;
    // Each side keeps the points in their own order (a scan's rows stay near in memory);
    // points on the plane alternate, so a flat set still halves.
    parts.resize(2);
    bool tie = false;
    for (std::uint32_t i = 0; i < std::uint32_t(p.size()); ++i) {
      const float x = p[i][axis];
      const bool upper = x > split || (x == split && (tie = !tie));
      parts[upper ? 1 : 0].ids.push_back(i);
    }
    for (Part& part : parts) {
      part.own.reserve(part.ids.size());
      for (std::uint32_t i : part.ids) part.own.push_back(p[i]);
    }
    tbb::parallel_invoke([&] { parts[0].Build(leaf); }, [&] { parts[1].Build(leaf); });
  }

  // Searches the query's own side, then the other side's tree if the split plane is nearer
  // than the worst distance found so far (every point there lies beyond the plane). The
  // result set translates a tree's indices through its part's `ids`.
  template <typename Result>
  void Search(const Eigen::Vector3f& q, Result* r) const {
    if (parts.size() == 1) {
      r->ids = &parts[0].ids;
      parts[0].tree->findNeighbors(*r, q.data(), nanoflann::SearchParams());
      return;
    }
    const int first = q[axis] < split ? 0 : 1;
    for (int k = 0; k < 2; ++k) {
      const Part& part = parts[std::size_t(k == 0 ? first : 1 - first)];
      const float plane = q[axis] - split;
      if (k == 1 && plane * plane >= r->worstDist()) return;
      r->ids = &part.ids;
      part.tree->findNeighbors(*r, q.data(), nanoflann::SearchParams());
    }
  }
};

KnnIndex::KnnIndex(const std::vector<Eigen::Vector3f>& points, int leaf_size)
    : impl_(std::make_unique<Impl>(points, leaf_size)) {}
KnnIndex::~KnnIndex() = default;

std::size_t KnnIndex::size() const { return impl_->points->size(); }

void KnnIndex::Knn(const Eigen::Vector3f& q, int k, std::vector<std::uint32_t>* idx, std::vector<float>* d2) const {
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(std::max(k, 0)), size());
  idx->clear();
  d2->clear();
  if (n == 0) return;
  BoundedKnn r{n, std::numeric_limits<float>::infinity(), idx, d2};
  impl_->Search(q, &r);
}

void KnnIndex::Radius(const Eigen::Vector3f& q, float radius, std::vector<std::uint32_t>* idx, std::vector<float>* d2,
                      bool nearest_first) const {
  // One buffer per thread: radius queries come by the hundred thousand, and each would
  // otherwise grow a vector of its own.
  thread_local std::vector<std::pair<float, std::uint32_t>> all;
  all.clear();
  WithinRadius r{radius * radius, &all};  // strictly within, as nanoflann's radius search has it
  impl_->Search(q, &r);
  if (nearest_first) std::sort(all.begin(), all.end());
  idx->resize(all.size());
  d2->resize(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    (*idx)[i] = all[i].second;
    (*d2)[i] = all[i].first;
  }
}

std::uint32_t KnnIndex::Nearest(const Eigen::Vector3f& q, float* sq_distance) const {
  if (size() == 0) throw Error("nearest-neighbour query on an empty point set");
  BoundedNearest r{std::numeric_limits<float>::infinity()};
  impl_->Search(q, &r);
  if (sq_distance) *sq_distance = r.worst;
  return r.index();
}

bool KnnIndex::NearestWithin(const Eigen::Vector3f& q, float max_sq_distance, std::uint32_t* index,
                             float* sq_distance) const {
  if (size() == 0) return false;
  BoundedNearest r{max_sq_distance};
  impl_->Search(q, &r);
  if (!r.found) return false;
  *index = r.index();
  *sq_distance = r.worst;
  return true;
}

}  // namespace sherd
