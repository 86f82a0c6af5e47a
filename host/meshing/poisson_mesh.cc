// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/meshing/poisson_mesh.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <utility>
#include <vector>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/geometry/cell_grid.h"
#include "common/geometry/knn.h"
#include "common/io/obj.h"
#include "common/io/ply.h"
#include "host/meshing/cgal_poisson.h"
#include "host/meshing/marching_tetrahedra.h"

namespace sherd {
namespace fs = std::filesystem;

#if !SHERD_WITH_CGAL
bool CgalPoissonBuilt() { return false; }
TriangleMesh CgalPoisson(const PointCloud&, const PoissonOptions&) {
  throw InputError("Poisson: this build has no CGAL mesher (SHERD_WITH_CGAL=OFF); use screened");
}
#endif

PoissonMethod PoissonMethodFromName(const std::string& name) {
  if (name == "screened") return PoissonMethod::kScreened;
  if (name == "cgal") {
    SHERD_CHECK_INPUT(CgalPoissonBuilt(), "Poisson: this build has no CGAL mesher (SHERD_WITH_CGAL=OFF); use screened");
    return PoissonMethod::kCgal;
  }
  throw InputError(Cat("Poisson: no method '", name, "' (screened or cgal)"));
}

const char* PoissonMethodName(PoissonMethod method) { return method == PoissonMethod::kScreened ? "screened" : "cgal"; }

void PoissonOptions::Check() const {
  screened.Check();
  SHERD_CHECK_INPUT(project_spacings >= 0, "Poisson: projection radius must not be negative");
  SHERD_CHECK_INPUT(sample_mm > 0, "Poisson: sample size must be positive");
  SHERD_CHECK_INPUT(min_angle_deg > 0 && min_angle_deg <= 30, "Poisson: min angle must be in (0, 30] degrees");
  SHERD_CHECK_INPUT(max_radius > 0 && max_distance > 0, "Poisson: facet bounds must be positive");
}

namespace {

void WriteStl(const fs::path& path, const TriangleMesh& m) {
  std::string bytes(80, '\0');
  std::memcpy(bytes.data(), "binary STL written by sherd, millimetres", 40);
  auto put = [&](const void* p, std::size_t n) { bytes.append(static_cast<const char*>(p), n); };
  const std::uint32_t count = std::uint32_t(m.triangles.size());
  put(&count, 4);
  for (const auto& t : m.triangles) {
    const Eigen::Vector3f a = m.vertices[std::size_t(t[0])], b = m.vertices[std::size_t(t[1])],
                          c = m.vertices[std::size_t(t[2])];
    const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
    for (const Eigen::Vector3f* v : {&n, &a, &b, &c}) put(v->data(), 12);
    const std::uint16_t attributes = 0;
    put(&attributes, 2);
  }
  WriteFileAtomically(path, bytes);
}

}  // namespace

TriangleMesh PoissonMesh(const PointCloud& cloud, const PoissonOptions& o, ScreenedPoissonReport* report) {
  o.Check();
  SHERD_CHECK_INPUT(cloud.HasNormals(), "Poisson: the cloud needs normals");
  if (o.method == PoissonMethod::kCgal) {
    TriangleMesh mesh = CgalPoisson(cloud, o);
    if (cloud.HasColors()) ColourVertices(&mesh, cloud, KnnIndex(cloud.positions));
    return mesh;
  }
  TriangleMesh mesh = MarchingTetrahedra(ScreenedPoissonField(cloud, o.screened, report));
  if (mesh.triangles.empty()) throw Error(Cat("screened Poisson of ", cloud.size(), " points gave no surface"));
  if (o.project_spacings > 0 || cloud.HasColors()) {
    const KnnIndex index(cloud.positions);
    if (o.project_spacings > 0) ProjectToPoints(&mesh, cloud, index, o.project_spacings * MedianSpacing(cloud, index));
    if (cloud.HasColors()) ColourVertices(&mesh, cloud, index);
  }
  mesh.ComputeVertexNormals();
  return mesh;
}

void ColourVertices(TriangleMesh* mesh, const PointCloud& cloud, const KnnIndex& index) {
  SHERD_CHECK_INPUT(cloud.HasColors() && index.size() == cloud.size(), "mesh colours: the cloud has no colours");
  mesh->colors.resize(mesh->vertices.size());
  tbb::parallel_for(std::size_t(0), mesh->vertices.size(), [&](std::size_t v) {
    std::vector<std::uint32_t> ids;
    std::vector<float> d2;
    index.Knn(mesh->vertices[v], 6, &ids, &d2);
    // Inverse-distance weights over the nearest few: a vertex between two points takes
    // both, one on a point takes it.
    double w_sum = 0, c[3] = {0, 0, 0};
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const double w = 1.0 / (std::sqrt(double(d2[k])) + 1e-3);
      for (int i = 0; i < 3; ++i) c[i] += w * cloud.colors[ids[k]][std::size_t(i)];
      w_sum += w;
    }
    for (int i = 0; i < 3; ++i) mesh->colors[v][std::size_t(i)] = std::uint8_t(std::lround(c[i] / w_sum));
  });
}

double MedianSpacing(const PointCloud& cloud, const KnnIndex& index) {
  SHERD_CHECK_INPUT(cloud.size() >= 2, "point spacing: ", cloud.size(), " points");
  SHERD_CHECK_INPUT(index.size() == cloud.size(), "point spacing: the index holds ", index.size(),
                    " points, the cloud ", cloud.size());
  const std::size_t step = std::max<std::size_t>(1, cloud.size() / 10000);
  std::vector<float> d;
  std::vector<std::uint32_t> ids;
  std::vector<float> d2;
  for (std::size_t i = 0; i < cloud.size(); i += step) {
    index.Knn(cloud.positions[i], 2, &ids, &d2);  // itself, then its nearest
    d.push_back(std::sqrt(d2.back()));
  }
  std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(d.size() / 2), d.end());
  return double(d[d.size() / 2]);
}

long ProjectToPoints(TriangleMesh* mesh, const PointCloud& cloud, const KnnIndex& index, double radius_mm) {
  SHERD_CHECK_INPUT(cloud.HasNormals(), "projection onto points: the cloud needs normals");
  SHERD_CHECK_INPUT(radius_mm > 0, "projection onto points: the radius must be positive");
  SHERD_CHECK_INPUT(index.size() == cloud.size(), "projection onto points: the index holds ", index.size(),
                    " points, the cloud ", cloud.size());
  const float r = float(radius_mm);
  mesh->ComputeVertexNormals();
  std::atomic<long> moved{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, mesh->vertices.size(), 1024), [&](const auto& range) {
    std::vector<std::uint32_t> ids;
    std::vector<float> d2;
    std::vector<std::pair<std::uint32_t, double>> near;  // point, weight
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      Eigen::Vector3f& v = mesh->vertices[i];
      const Eigen::Vector3d p = v.cast<double>(), own = mesh->normals[i].cast<double>();
      index.Radius(v, r, &ids, &d2);
      near.clear();
      Eigen::Vector3d centre = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
      double weight = 0;
      for (std::size_t k = 0; k < ids.size(); ++k) {
        // Only points on this side: the other face of a thin wall faces the other way.
        const Eigen::Vector3d n = cloud.normals[ids[k]].cast<double>();
        if (n.dot(own) < 0.5) continue;
        // A smooth bump that falls to zero at the radius, so points entering or leaving the
        // neighbourhood of nearby vertices do not make steps in the surface.
        const double t = 1 - double(d2[k]) / double(r * r), w = t * t;
        near.emplace_back(ids[k], w);
        centre += w * cloud.positions[ids[k]].cast<double>();
        normal += w * n;
        weight += w;
      }
      if (near.size() < 4 || weight <= 0 || normal.norm() < 1e-9) continue;
      centre /= weight;
      normal.normalize();
      // The plane through the points' centroid; with enough points, the height at the vertex
      // of the quadric h(a, b) fitted over that plane (one moving-least-squares step), which
      // follows curvature the plane cuts across and so allows a radius wide enough to
      // average the noise.
      double height = (centre - p).dot(normal);
      if (near.size() >= 10) {
        const Eigen::Vector3d t1 = normal.unitOrthogonal(), t2 = normal.cross(t1);
        Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
        Eigen::Matrix<double, 6, 1> atb = Eigen::Matrix<double, 6, 1>::Zero();
        for (const std::pair<std::uint32_t, double>& pw : near) {
          const double w = pw.second;
          const Eigen::Vector3d q = cloud.positions[pw.first].cast<double>() - p;
          const double a = q.dot(t1) / radius_mm, b = q.dot(t2) / radius_mm;  // O(1) terms
          Eigen::Matrix<double, 6, 1> row;
          row << 1, a, b, a * a, a * b, b * b;
          ata.noalias() += w * row * row.transpose();
          atb.noalias() += w * q.dot(normal) * row;
        }
        const double damping = 1e-6 * ata(0, 0);
        for (int d = 0; d < 6; ++d) ata(d, d) += damping;
        const double h0 = ata.ldlt().solve(atb)[0];
        if (std::isfinite(h0) && std::abs(h0) <= radius_mm) height = h0;
      }
      height = std::clamp(height, -radius_mm, radius_mm);
      v = (p + height * normal).cast<float>();
      ++moved;
    }
  });
  return moved.load();
}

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
