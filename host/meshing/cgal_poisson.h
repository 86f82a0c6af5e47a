// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// CGAL's Poisson reconstruction with Delaunay refinement (PoissonMethod::kCgal), inside
// sherd_meshing; built only with SHERD_WITH_CGAL.
#include "common/geometry/geometry.h"
#include "host/meshing/poisson_mesh.h"

namespace sherd {

// False in a build without CGAL; CgalPoisson is then not there to call.
bool CgalPoissonBuilt();

// Thins the cloud to one point per options.sample_mm cell, then reconstructs; throws
// InputError for too few points, Error when CGAL finds no surface.
TriangleMesh CgalPoisson(const PointCloud& cloud, const PoissonOptions& options);

}  // namespace sherd
