// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A watertight surface from the fused cloud, by one of two methods:
//  - screened Poisson (Kazhdan & Hoppe 2013; host/screened_poisson.h), its indicator's zero
//    set cut by marching tetrahedra: the default, nearer the points and several times faster;
//  - Poisson (Kazhdan, Bolitho & Hoppe 2006) as CGAL implements it (the indicator solved on
//    a refined Delaunay mesh, its level set meshed by Delaunay refinement): far fewer,
//    better-shaped triangles.
// Meshes are written as PLY, STL or OBJ by their extension.

#include <filesystem>
#include <string>

#include "common/geometry/geometry.h"
#include "common/geometry/knn.h"
#include "host/meshing/screened_poisson.h"

namespace sherd {

enum class PoissonMethod { kScreened, kCgal };

// "screened" or "cgal"; throws InputError for any other name.
PoissonMethod PoissonMethodFromName(const std::string& name);
const char* PoissonMethodName(PoissonMethod method);

struct PoissonOptions {
  PoissonMethod method = PoissonMethod::kScreened;
  ScreenedPoissonOptions screened;  // the grid's step is screened.voxel_mm
  // Screened: each vertex then moved onto the points' surface (host ProjectToPoints) within
  // this many point spacings (the median distance from a point to its nearest neighbour).
  // χ blurs the surface over a grid cell or two; the points do not. 0: off.
  double project_spacings = 4;
  // CGAL: the cloud is thinned to one point per cell of this size first. Poisson smooths at the
  // scale of its input: on the amphora, 0.5 mm gives 0.085 mm RMS, 1 mm 0.22 mm.
  double sample_mm = 0.5;
  double min_angle_deg = 20;  // facets' smallest angle
  // Facet size bounds, in samples: CGAL's defaults (30, 0.375) make a coarse mesh of
  // centimetre facets; a record of a relic wants them about a sample across.
  double max_radius = 1.5;    // facets' Delaunay ball radius
  double max_distance = 0.1;  // facets' centre to the surface
  void Check() const;
};

// Throws Error if the reconstruction fails (too few points, normals that do not agree).
// `report`, if given, receives the screened method's grids.
TriangleMesh PoissonMesh(const PointCloud& cloud, const PoissonOptions& options = {},
                         ScreenedPoissonReport* report = nullptr);

// Moves each vertex of `mesh` along the points' normal onto the surface of the cloud's
// points within `radius_mm` that face its way: the height at the vertex of a quadric fitted
// over their plane by distance-weighted least squares (a plane with fewer than 10 points;
// vertices with fewer than 4 stay). Moves are at most `radius_mm`; the mesh's connectivity
// is kept. Returns how many vertices moved. The cloud needs normals; `index` is over its
// positions.
long ProjectToPoints(TriangleMesh* mesh, const PointCloud& cloud, const KnnIndex& index, double radius_mm);

// Each vertex's colour from the cloud's nearest points (the cloud must have colours).
// PoissonMesh calls it for a coloured cloud: a model's colours stay on its mesh.
void ColourVertices(TriangleMesh* mesh, const PointCloud& cloud, const KnnIndex& index);

// The median distance from a point to its nearest neighbour (over at most 10 000 of them);
// `index` is over the cloud's positions.
double MedianSpacing(const PointCloud& cloud, const KnnIndex& index);

// PLY, STL (binary) or OBJ, by the extension; throws InputError for any other.
void WriteMesh(const std::filesystem::path& path, const TriangleMesh& mesh);

}  // namespace sherd
