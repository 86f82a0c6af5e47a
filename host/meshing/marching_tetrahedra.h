// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The zero set of a grid function as a triangle mesh by marching tetrahedra: each grid cell
// is cut into the six tetrahedra around its main diagonal (the same cut in every cell, so
// neighbours agree on their shared faces) and the function, linear in each, is cut at zero.
// Unlike marching cubes or Surface Nets there is no ambiguous case, so the mesh of a field
// whose border is positive is closed and manifold: every edge joins exactly two triangles.

#include "common/geometry/geometry.h"
#include "host/meshing/surface_nets.h"

namespace sherd {

// Negative inside; triangles face outward (towards positive values). Samples exactly zero
// count as outside.
TriangleMesh MarchingTetrahedra(const VoxelField& field);

}  // namespace sherd
