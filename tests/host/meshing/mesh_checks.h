// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Checks on meshes, and simple shapes, shared by the host tests (and the mesh benchmark).
#include <map>
#include <utility>

#include "common/geometry/geometry.h"

namespace sherd::testing {

// A closed box from the origin to (x, y, z), its triangles wound outward.
inline TriangleMesh Box(float x, float y, float z) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({i & 1 ? x : 0, i & 2 ? y : 0, i & 4 ? z : 0});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// Watertight: every edge is shared by exactly two triangles, in opposite directions.
inline bool Watertight(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  for (const auto& [e, count] : directed)
    if (count != 1 || !directed.count({e.second, e.first})) return false;
  return !m.triangles.empty();
}

// Closed: no border, every directed edge used as often as its reverse (edges may be shared
// by more than two triangles).
inline bool Closed(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  for (const auto& [e, count] : directed) {
    const auto back = directed.find({e.second, e.first});
    if (back == directed.end() || back->second != count) return false;
  }
  return !m.triangles.empty();
}

// Directed edges used more than once (where more than two triangles meet).
inline long NonManifoldEdges(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  long n = 0;
  for (const auto& [e, count] : directed) n += count > 1;
  return n;
}

}  // namespace sherd::testing
