// SPDX-License-Identifier: GPL-3.0-or-later
// LinkPoints (feature_lines.h): flagged points to polylines through a spanning tree.
#include <algorithm>
#include <numeric>
#include <vector>

#include "host/drawing/feature_lines.h"

namespace sherd {
namespace {

struct Edge {
  float length;
  std::uint32_t a, b;
};

struct DisjointSets {
  std::vector<std::uint32_t> parent;
  explicit DisjointSets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t Find(std::uint32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  bool Join(std::uint32_t a, std::uint32_t b) {
    a = Find(a), b = Find(b);
    if (a == b) return false;
    parent[a] = b;
    return true;
  }
};

using Tree = std::vector<std::vector<std::pair<std::uint32_t, float>>>;

// Kruskal over the pairs closer than `link`.
Tree SpanningForest(const std::vector<Eigen::Vector3f>& pts, float link) {
  const KnnIndex index(pts);
  std::vector<Edge> edges;
  std::vector<std::uint32_t> nb;
  std::vector<float> d2;
  for (std::uint32_t i = 0; i < pts.size(); ++i) {
    index.Radius(pts[i], link, &nb, &d2, false);
    for (std::size_t k = 0; k < nb.size(); ++k)
      if (nb[k] > i) edges.push_back({std::sqrt(d2[k]), i, nb[k]});
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.length < y.length; });
  DisjointSets sets(pts.size());
  Tree tree(pts.size());
  for (const Edge& e : edges)
    if (sets.Join(e.a, e.b)) tree[e.a].push_back({e.b, e.length}), tree[e.b].push_back({e.a, e.length});
  return tree;
}

// Distances from `from` over the live part of the tree, and each node's predecessor.
std::uint32_t Farthest(const Tree& tree, const std::vector<std::uint8_t>& alive, std::uint32_t from,
                       std::vector<float>* dist, std::vector<std::uint32_t>* prev, std::vector<std::uint32_t>* reached) {
  reached->assign(1, from);
  (*dist)[from] = 0;
  (*prev)[from] = from;
  std::uint32_t best = from;
  for (std::size_t k = 0; k < reached->size(); ++k) {
    const std::uint32_t i = (*reached)[k];
    if ((*dist)[i] > (*dist)[best]) best = i;
    for (const auto& [j, w] : tree[i]) {
      if (!alive[j] || j == (*prev)[i]) continue;
      (*dist)[j] = (*dist)[i] + w;
      (*prev)[j] = i;
      reached->push_back(j);
    }
  }
  return best;
}

}  // namespace

std::vector<std::vector<Eigen::Vector3f>> LinkPoints(const std::vector<Eigen::Vector3f>& pts, double link_mm,
                                                     double min_length_mm) {
  std::vector<std::vector<Eigen::Vector3f>> out;
  if (pts.size() < 2) return out;
  const Tree tree = SpanningForest(pts, float(link_mm));
  std::vector<std::uint8_t> alive(pts.size(), 1);
  std::vector<float> dist(pts.size());
  std::vector<std::uint32_t> prev(pts.size()), reached;
  // Each pass takes one live part's longest path, or drops the part when that is too short.
  for (std::uint32_t seed = 0; seed < pts.size(); ++seed) {
    while (alive[seed]) {
      const std::uint32_t a = Farthest(tree, alive, seed, &dist, &prev, &reached);
      const std::uint32_t b = Farthest(tree, alive, a, &dist, &prev, &reached);
      if (dist[b] < min_length_mm) {
        for (const std::uint32_t i : reached) alive[i] = 0;
        break;
      }
      std::vector<Eigen::Vector3f> path;
      for (std::uint32_t i = b;; i = prev[i]) {
        path.push_back(pts[i]);
        alive[i] = 0;
        if (i == a) break;
      }
      out.push_back(std::move(path));
    }
  }
  return out;
}

}  // namespace sherd
