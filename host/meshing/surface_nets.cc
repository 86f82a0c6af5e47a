// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/meshing/surface_nets.h"

#include <array>

#include "common/base/error.h"

namespace sherd {

TriangleMesh SurfaceNets(const VoxelField& f) {
  SHERD_CHECK_INPUT(f.nx >= 2 && f.ny >= 2 && f.nz >= 2, "surface nets: the grid needs at least 2 samples a side");
  SHERD_CHECK_INPUT(f.values.size() == std::size_t(f.nx) * std::size_t(f.ny) * std::size_t(f.nz),
                    "surface nets: ", f.values.size(), " values for a ", f.nx, "x", f.ny, "x", f.nz, " grid");
  TriangleMesh m;
  const int cx = f.nx - 1, cy = f.ny - 1, cz = f.nz - 1;
  auto cell = [&](int i, int j, int k) { return std::size_t(i) + std::size_t(cx) * (std::size_t(j) + std::size_t(cy) * std::size_t(k)); };
  std::vector<int> vertex(std::size_t(cx) * std::size_t(cy) * std::size_t(cz), -1);
  static const int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
  static const int kEdge[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3}, {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  for (int k = 0; k < cz; ++k)
    for (int j = 0; j < cy; ++j)
      for (int i = 0; i < cx; ++i) {
        std::array<float, 8> v;
        int inside = 0;
        for (int c = 0; c < 8; ++c) {
          v[std::size_t(c)] = f.At(i + kCorner[c][0], j + kCorner[c][1], k + kCorner[c][2]);
          inside += v[std::size_t(c)] < 0;
        }
        if (inside == 0 || inside == 8) continue;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        int crossings = 0;
        for (const auto& e : kEdge) {
          const float a = v[std::size_t(e[0])], b = v[std::size_t(e[1])];
          if ((a < 0) == (b < 0)) continue;
          const double t = double(a) / double(a - b);
          const Eigen::Vector3d pa(kCorner[e[0]][0], kCorner[e[0]][1], kCorner[e[0]][2]);
          const Eigen::Vector3d pb(kCorner[e[1]][0], kCorner[e[1]][1], kCorner[e[1]][2]);
          sum += pa + t * (pb - pa);
          ++crossings;
        }
        vertex[cell(i, j, k)] = int(m.vertices.size());
        m.vertices.push_back((f.Position(i, j, k) + f.step * sum / crossings).cast<float>());
      }
  // One quad per crossed grid edge. Around an edge along axis a, the four cells lie in the
  // plane of the next two axes (b, c) = (a+1, a+2) mod 3, listed counter-clockwise as seen
  // from +a; that faces +a, which is outward when the edge's lower end is inside.
  const int n[3] = {f.nx, f.ny, f.nz};
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    int p[3];
    for (p[2] = 0; p[2] < n[2]; ++p[2])
      for (p[1] = 0; p[1] < n[1]; ++p[1])
        for (p[0] = 0; p[0] < n[0]; ++p[0]) {
          if (p[a] + 1 >= n[a] || p[b] < 1 || p[c] < 1 || p[b] >= n[b] - 1 || p[c] >= n[c] - 1) continue;
          int q[3] = {p[0], p[1], p[2]};
          ++q[a];
          const bool lower_inside = f.At(p[0], p[1], p[2]) < 0, upper_inside = f.At(q[0], q[1], q[2]) < 0;
          if (lower_inside == upper_inside) continue;
          int quad[4];
          const int offsets[4][2] = {{-1, -1}, {0, -1}, {0, 0}, {-1, 0}};
          bool ok = true;
          for (int s = 0; s < 4; ++s) {
            int r[3] = {p[0], p[1], p[2]};
            r[b] += offsets[s][0];
            r[c] += offsets[s][1];
            quad[s] = vertex[cell(r[0], r[1], r[2])];
            ok = ok && quad[s] >= 0;
          }
          if (!ok) continue;
          if (!lower_inside) std::swap(quad[1], quad[3]);
          m.triangles.emplace_back(quad[0], quad[1], quad[2]);
          m.triangles.emplace_back(quad[0], quad[2], quad[3]);
        }
  }
  return m;
}

}  // namespace sherd
