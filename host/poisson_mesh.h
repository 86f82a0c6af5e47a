// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A watertight surface from the fused cloud: Poisson surface reconstruction (Kazhdan,
// Bolitho & Hoppe 2006) as CGAL implements it (an implicit indicator function solved on a
// refined Delaunay mesh, its level set meshed by Delaunay refinement), and meshes written
// as PLY, STL or OBJ by their extension.

#include <filesystem>

#include "common/geometry.h"

namespace sherd {

struct PoissonOptions {
  // The cloud is thinned to one point per cell of this size first. Poisson smooths at the
  // scale of its input: on the amphora, 0.5 mm gives 0.085 mm RMS, 1 mm 0.22 mm.
  double sample_mm = 0.5;
  double min_angle_deg = 20;  // facets' smallest angle
  // Facet size bounds, in samples: CGAL's defaults (30, 0.375) make a coarse mesh of
  // centimetre facets; a record of a relic wants them about a sample across.
  double max_radius = 1.5;      // facets' Delaunay ball radius
  double max_distance = 0.1;    // facets' centre to the surface
  void Check() const;
};

// Throws Error if the reconstruction fails (too few points, normals that do not agree).
TriangleMesh PoissonMesh(const PointCloud& cloud, const PoissonOptions& options = {});

// PLY, STL (binary) or OBJ, by the extension; throws InputError for any other.
void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh);

}  // namespace sherd
