// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/knn.h"

#include <nanoflann.hpp>

#include "common/error.h"

namespace sherd {

namespace {
struct Adaptor {
  const std::vector<Eigen::Vector3f>* pts;
  std::size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)[i][static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3,
                                                 std::uint32_t>;
}  // namespace

struct KnnIndex::Impl {
  Adaptor adaptor;
  Tree tree;
  Impl(const std::vector<Eigen::Vector3f>& p, int leaf)
      : adaptor{&p}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(static_cast<std::size_t>(leaf))) {
    tree.buildIndex();
  }
};

KnnIndex::KnnIndex(const std::vector<Eigen::Vector3f>& points, int leaf_size)
    : impl_(std::make_unique<Impl>(points, leaf_size)) {}
KnnIndex::~KnnIndex() = default;

std::size_t KnnIndex::size() const { return impl_->adaptor.pts->size(); }

void KnnIndex::Knn(const Eigen::Vector3f& q, int k, std::vector<std::uint32_t>* idx,
                   std::vector<float>* d2) const {
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(std::max(k, 0)), size());
  idx->resize(n);
  d2->resize(n);
  if (n == 0) return;
  const std::size_t found = impl_->tree.knnSearch(q.data(), n, idx->data(), d2->data());
  idx->resize(found);
  d2->resize(found);
}

void KnnIndex::Radius(const Eigen::Vector3f& q, float radius, std::vector<std::uint32_t>* idx,
                      std::vector<float>* d2) const {
  std::vector<std::pair<std::uint32_t, float>> hits;
  nanoflann::SearchParams params;
  params.sorted = true;
  impl_->tree.radiusSearch(q.data(), radius * radius, hits, params);
  idx->resize(hits.size());
  d2->resize(hits.size());
  for (std::size_t i = 0; i < hits.size(); ++i) {
    (*idx)[i] = hits[i].first;
    (*d2)[i] = hits[i].second;
  }
}

std::uint32_t KnnIndex::Nearest(const Eigen::Vector3f& q, float* sq_distance) const {
  if (size() == 0) throw Error("nearest-neighbour query on an empty point set");
  std::uint32_t i = 0;
  float d2 = 0;
  impl_->tree.knnSearch(q.data(), 1, &i, &d2);
  if (sq_distance) *sq_distance = d2;
  return i;
}

}  // namespace sherd
