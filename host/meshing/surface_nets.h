// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A closed triangle mesh of the zero set of a function sampled on a regular grid (negative
// inside), by Surface Nets (Gibson 1998): one vertex per grid cell the surface crosses, at
// the mean of the crossings on the cell's edges, and one quad (two triangles) per grid
// edge the surface crosses, joining the four cells around it. Two fields whose zero sets
// share a stretch of surface give the same vertices along it.

#include <Eigen/Core>
#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

struct VoxelField {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // the sample (0, 0, 0)
  double step = 1;                                   // mm between samples
  int nx = 0, ny = 0, nz = 0;
  std::vector<float> values;  // x fastest, then y, then z
  std::size_t Index(int i, int j, int k) const { return std::size_t(i) + std::size_t(nx) * (std::size_t(j) + std::size_t(ny) * std::size_t(k)); }
  float At(int i, int j, int k) const { return values[Index(i, j, k)]; }
  Eigen::Vector3d Position(int i, int j, int k) const { return origin + step * Eigen::Vector3d(i, j, k); }
};

// Triangles face outward (towards positive values). The field's border samples must be
// positive (outside) for the mesh to be closed.
TriangleMesh SurfaceNets(const VoxelField& field);

}  // namespace sherd
