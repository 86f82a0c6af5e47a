// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/meshing/marching_tetrahedra.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <unordered_map>

#include "common/base/error.h"

namespace sherd {
namespace {

// Corners of a cell by bit: x = 1, y = 2, z = 4. The six tetrahedra are the monotone paths
// from corner 0 to corner 7, so every tetrahedron edge runs from a corner c to a corner
// c | d with d > 0: the edge is named by c's grid node and the direction d.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

Eigen::Vector3i Offset(int c) { return {c & 1, (c >> 1) & 1, (c >> 2) & 1}; }

int Det(const Eigen::Vector3i& a, const Eigen::Vector3i& b, const Eigen::Vector3i& c) { return a.dot(b.cross(c)); }

class Extractor {
 public:
  explicit Extractor(const VoxelField& f) : f_(f) {}

  void Cell(int i, int j, int k) {
    std::array<float, 8> v;
    int inside = 0;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3i o = Offset(c);
      v[std::size_t(c)] = f_.At(i + o.x(), j + o.y(), k + o.z());
      inside += v[std::size_t(c)] < 0;
    }
    if (inside == 0 || inside == 8) return;
    for (const auto& t : kTets) Tet(Eigen::Vector3i(i, j, k), t, v);
  }

  TriangleMesh Take() { return std::move(m_); }

 private:
  // The vertex where the edge between corners a and b (one inside, one outside) crosses zero.
  int Crossing(const Eigen::Vector3i& cell, int a, int b, const std::array<float, 8>& v) {
    if (a > b) std::swap(a, b);
    const Eigen::Vector3i p = cell + Offset(a);
    const std::uint64_t node = f_.Index(p.x(), p.y(), p.z());
    const std::uint64_t key = node * 8 + std::uint64_t(a ^ b);
    auto [it, fresh] = vertex_.try_emplace(key, int(m_.vertices.size()));
    if (fresh) {
      const double va = v[std::size_t(a)], vb = v[std::size_t(b)];
      // Kept off the corners: two crossings at one corner would be two vertices at one
      // position, which a file without indices (STL) merges into a pinch.
      const double t = std::clamp(va / (va - vb), 0.005, 0.995);
      const Eigen::Vector3d pa = f_.Position(p.x(), p.y(), p.z());
      const Eigen::Vector3d d = Offset(a ^ b).cast<double>() * f_.step;
      m_.vertices.push_back((pa + t * d).cast<float>());
    }
    return it->second;
  }

  void Tet(const Eigen::Vector3i& cell, const int (&t)[4], const std::array<float, 8>& v) {
    int in[4], out[4], ni = 0, no = 0;
    for (int c : t) (v[std::size_t(c)] < 0 ? in[ni++] : out[no++]) = c;
    if (ni == 0 || no == 0) return;
    // Orientation from the corners' integer positions: the triangle cut off around a lone
    // corner lies on the rays from it, so it turns the same way as the opposite face.
    auto tri = [&](int a, int b, int c) { m_.triangles.emplace_back(a, b, c); };
    if (ni == 1 || no == 1) {
      const bool lone_inside = ni == 1;
      const int apex = lone_inside ? in[0] : out[0];
      const int* rest = lone_inside ? out : in;
      int r0 = rest[0], r1 = rest[1], r2 = rest[2];
      const Eigen::Vector3i o = Offset(apex);
      const int det = Det(Offset(r0) - o, Offset(r1) - o, Offset(r2) - o);
      // Facing away from a lone inside corner, towards a lone outside one.
      if ((det > 0) != lone_inside) std::swap(r1, r2);
      tri(Crossing(cell, apex, r0, v), Crossing(cell, apex, r1, v), Crossing(cell, apex, r2, v));
      return;
    }
    int i1 = in[0], i2 = in[1], o1 = out[0], o2 = out[1];
    const Eigen::Vector3i base = Offset(i1);
    if (Det(Offset(i2) - base, Offset(o1) - base, Offset(o2) - base) < 0) std::swap(o1, o2);
    const int q0 = Crossing(cell, i1, o1, v), q1 = Crossing(cell, i1, o2, v), q2 = Crossing(cell, i2, o2, v),
              q3 = Crossing(cell, i2, o1, v);
    tri(q0, q1, q2);
    tri(q0, q2, q3);
  }

  const VoxelField& f_;
  TriangleMesh m_;
  std::unordered_map<std::uint64_t, int> vertex_;
};

}  // namespace

TriangleMesh MarchingTetrahedra(const VoxelField& f) {
  SHERD_CHECK_INPUT(f.nx >= 2 && f.ny >= 2 && f.nz >= 2,
                    "marching tetrahedra: the grid needs at least 2 samples a side");
  SHERD_CHECK_INPUT(f.values.size() == std::size_t(f.nx) * std::size_t(f.ny) * std::size_t(f.nz),
                    "marching tetrahedra: ", f.values.size(), " values for a ", f.nx, "x", f.ny, "x", f.nz, " grid");
  Extractor x(f);
  for (int k = 0; k + 1 < f.nz; ++k)
    for (int j = 0; j + 1 < f.ny; ++j)
      for (int i = 0; i + 1 < f.nx; ++i) x.Cell(i, j, k);
  return x.Take();
}

}  // namespace sherd
