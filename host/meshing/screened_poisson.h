// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Screened Poisson surface reconstruction (Kazhdan & Hoppe 2013): the indicator function χ
// of the solid whose gradient best matches the points' normals and whose value at the
// points is held to the surface's level,
//   E(χ) = ∫ |∇χ − V|² + α · Σ_p a_p χ(p)²          (KH13 eq. 3, with χ − ½ written χ)
// V being the normals splatted with their share of surface area a_p. It is solved here on
// regular grids rather than an octree: a whole coarse grid first, then finer grids, each
// only in a band around the points and started from the coarser solution (cascadic
// multigrid; KH13 §4), by conjugate gradients with a diagonal preconditioner.

#include <vector>

#include "common/geometry/geometry.h"
#include "host/meshing/surface_nets.h"

namespace sherd {

struct ScreenedPoissonOptions {
  double voxel_mm = 1;  // step of the finest grid
  // α: how hard the surface is held to the points, per unit of the finest grid's gradient
  // stiffness; 0 is the unscreened Poisson equation (which pulls curved surfaces inwards).
  double screening = 4;
  int coarse_cells = 32;     // the coarsest grid has about this many cells along its longest side
  int band_cells = 4;        // finer grids are solved this far from a point's cell
  int max_iterations = 300;  // conjugate-gradient iterations per grid
  double tolerance = 1e-6;   // relative residual at which a grid is solved
  int area_neighbours = 8;   // a point's share of surface from its k-th neighbour's distance
  void Check() const;
};

struct PoissonGridReport {
  double step_mm = 0;
  long nodes = 0;     // on the grid
  long unknowns = 0;  // solved for (the band)
  int iterations = 0;
  double relative_residual = 0;
};

struct ScreenedPoissonReport {
  std::vector<PoissonGridReport> grids;  // coarsest first
  double iso = 0;                        // the level of χ at the points, subtracted
};

// χ on the finest grid, negative inside and zero on the surface, with a positive border.
// The points need outward normals (inward ones give the same surface). Throws InputError on
// a cloud without normals or too few points, or a grid too large for memory.
VoxelField ScreenedPoissonField(const PointCloud& oriented, const ScreenedPoissonOptions& options = {},
                                ScreenedPoissonReport* report = nullptr);

}  // namespace sherd
