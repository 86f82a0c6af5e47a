// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Checks on meshes shared by the host tests (and the mesh benchmark).
#include <map>
#include <utility>

#include "common/geometry.h"

namespace sherd::testing {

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
