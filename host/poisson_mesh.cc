// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/poisson_mesh.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/poisson_surface_reconstruction.h>

#include <cstring>
#include <fstream>
#include <utility>
#include <vector>

#include "common/error.h"
#include "common/file_util.h"
#include "common/obj.h"
#include "common/ply.h"
#include "host/multiview.h"

namespace sherd {
namespace fs = std::filesystem;

void PoissonOptions::Check() const {
  SHERD_CHECK_INPUT(sample_mm > 0, "Poisson: sample size must be positive");
  SHERD_CHECK_INPUT(min_angle_deg > 0 && min_angle_deg <= 30, "Poisson: min angle must be in (0, 30] degrees");
  SHERD_CHECK_INPUT(max_radius > 0 && max_distance > 0, "Poisson: facet bounds must be positive");
}

TriangleMesh PoissonMesh(const PointCloud& cloud, const PoissonOptions& o) {
  o.Check();
  SHERD_CHECK_INPUT(cloud.HasNormals(), "Poisson: the cloud needs normals");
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
  if (!ok || mesh.number_of_faces() == 0) throw Error(Cat("Poisson reconstruction of ", sample.size(), " points failed"));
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

namespace {

void WriteStl(const fs::path& path, const TriangleMesh& m) {
  std::string bytes(80, '\0');
  std::memcpy(bytes.data(), "binary STL written by sherd, millimetres", 40);
  auto put = [&](const void* p, std::size_t n) { bytes.append(static_cast<const char*>(p), n); };
  const std::uint32_t count = std::uint32_t(m.triangles.size());
  put(&count, 4);
  for (const auto& t : m.triangles) {
    const Eigen::Vector3f a = m.vertices[std::size_t(t[0])], b = m.vertices[std::size_t(t[1])], c = m.vertices[std::size_t(t[2])];
    const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
    for (const Eigen::Vector3f* v : {&n, &a, &b, &c}) put(v->data(), 12);
    const std::uint16_t attributes = 0;
    put(&attributes, 2);
  }
  WriteFileAtomically(path, bytes);
}

}  // namespace

void WriteMesh(const fs::path& path, const TriangleMesh& mesh) {
  std::string ext = path.extension().string();
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".ply")
    WritePly(path, mesh);
  else if (ext == ".stl")
    WriteStl(path, mesh);
  else if (ext == ".obj")
    WriteObj(path, mesh);
  else
    throw InputError(Cat(path.string(), ": a mesh is written as .ply, .stl or .obj"));
}

}  // namespace sherd
