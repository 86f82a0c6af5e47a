// SPDX-License-Identifier: GPL-3.0-or-later
// TreeAssembly (host/assembly.h): paper 001's multi-fragment step as it stands.
#include <algorithm>
#include <numeric>

#include "host/splicing/assembly.h"
#include "host/splicing/contour_match.h"

namespace sherd {

Assembly TreeAssembly(int n, const std::vector<PairMatch>& matches, double tau) {
  Assembly out;
  out.assembly_from_fragment.assign(std::size_t(n), Rigid3d::Identity());
  out.component.assign(std::size_t(n), -1);
  out.edge_use.assign(matches.size(), EdgeUse::kNotCredible);
  std::vector<ScoredEdge> edges;
  for (const PairMatch& m : matches) edges.push_back({m.a, m.b, m.credible ? m.score : 0});
  std::vector<std::vector<std::pair<int, int>>> adjacent(static_cast<std::size_t>(n));  // (other, match)
  for (int e : MinimumSpanningTree(n, edges, tau)) {
    out.edge_use[std::size_t(e)] = EdgeUse::kTree;
    adjacent[std::size_t(matches[std::size_t(e)].a)].emplace_back(matches[std::size_t(e)].b, e);
    adjacent[std::size_t(matches[std::size_t(e)].b)].emplace_back(matches[std::size_t(e)].a, e);
  }
  for (std::size_t e = 0; e < matches.size(); ++e)
    if (out.edge_use[e] != EdgeUse::kTree && matches[e].credible && matches[e].score > tau)
      out.edge_use[e] = EdgeUse::kLoop;  // left out of the tree (a cycle), as §3.6 says
  // Each tree's poses, composed from its first piece outward; pieces alone are not placed.
  for (int root = 0; root < n; ++root) {
    if (out.component[std::size_t(root)] >= 0 || adjacent[std::size_t(root)].empty()) continue;
    const int c = out.components++;
    std::vector<int> stack{root};
    out.component[std::size_t(root)] = c;
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      for (const auto& [v, e] : adjacent[std::size_t(u)]) {
        if (out.component[std::size_t(v)] >= 0) continue;
        const PairMatch& m = matches[std::size_t(e)];
        // b_from_a maps a into b: the child's pose is its parent's composed with it.
        const Rigid3d parent_from_child = m.a == v ? m.b_from_a : m.b_from_a.inverse();
        out.assembly_from_fragment[std::size_t(v)] = out.assembly_from_fragment[std::size_t(u)] * parent_from_child;
        out.component[std::size_t(v)] = c;
        stack.push_back(v);
      }
    }
  }
  return out;
}

}  // namespace sherd
