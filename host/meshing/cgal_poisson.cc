// SPDX-License-Identifier: GPL-3.0-or-later
// The only file that includes CGAL (a build option: it is the slowest file to compile).
#include "host/meshing/cgal_poisson.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/poisson_surface_reconstruction.h>

#include <utility>
#include <vector>

#include "common/base/error.h"
#include "common/geometry/cell_grid.h"

namespace sherd {

bool CgalPoissonBuilt() { return true; }

TriangleMesh CgalPoisson(const PointCloud& cloud, const PoissonOptions& o) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  using Vector = Kernel::Vector_3;
  const PointCloud sample = SampleOnePerCell(cloud, o.sample_mm);
  SHERD_CHECK_INPUT(sample.size() >= 100, "Poisson: only ", sample.size(), " points after sampling at ", o.sample_mm,
                    " mm");
  std::vector<std::pair<Point, Vector>> points;
  points.reserve(sample.size());
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const auto& p = sample.positions[i];
    const auto& n = sample.normals[i];
    points.emplace_back(Point(p.x(), p.y(), p.z()), Vector(n.x(), n.y(), n.z()));
  }
  CGAL::Surface_mesh<Point> mesh;
  const bool ok = CGAL::poisson_surface_reconstruction_delaunay(
      points.begin(), points.end(), CGAL::First_of_pair_property_map<std::pair<Point, Vector>>(),
      CGAL::Second_of_pair_property_map<std::pair<Point, Vector>>(), mesh, o.sample_mm, o.min_angle_deg, o.max_radius,
      o.max_distance);
  if (!ok || mesh.number_of_faces() == 0)
    throw Error(Cat("Poisson reconstruction of ", sample.size(), " points failed"));
  TriangleMesh out;
  std::vector<int> id(mesh.number_of_vertices() + mesh.number_of_removed_vertices(), -1);
  for (auto v : mesh.vertices()) {
    const Point& p = mesh.point(v);
    id[std::size_t(v)] = int(out.vertices.size());
    out.vertices.emplace_back(float(p.x()), float(p.y()), float(p.z()));
  }
  for (auto f : mesh.faces()) {
    Eigen::Vector3i t;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      if (k < 3) t[k] = id[std::size_t(v)];
      ++k;
    }
    if (k == 3) out.triangles.push_back(t);
  }
  out.ComputeVertexNormals();
  return out;
}

}  // namespace sherd
