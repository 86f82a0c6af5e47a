// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/geometry/geometry.h"

#include <cmath>

#include "common/base/error.h"

namespace sherd {

void BoundingBox::Extend(const Eigen::Vector3d& p) {
  if (empty) {
    min = max = p;
    empty = false;
  } else {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
}

namespace {
template <typename A>
void CheckSized(const A& attr, std::size_t n, const char* what) {
  SHERD_CHECK_INPUT(attr.empty() || attr.size() == n, what, " has ", attr.size(),
                    " entries for ", n, " points");
}
}  // namespace

void PointCloud::Check() const {
  CheckSized(normals, size(), "normals");
  CheckSized(colors, size(), "colors");
  CheckSized(quality, size(), "quality");
  for (std::size_t i = 0; i < positions.size(); ++i)
    SHERD_CHECK_INPUT(positions[i].allFinite(), "point ", i, " is not finite");
}

BoundingBox PointCloud::Bounds() const {
  BoundingBox b;
  for (const auto& p : positions) b.Extend(p.cast<double>());
  return b;
}

void PointCloud::Append(const PointCloud& other) {
  const bool was_empty = empty();
  auto join = [&](auto& mine, const auto& theirs, const char* what) {
    SHERD_CHECK_INPUT(was_empty || mine.empty() == theirs.empty(),
                      "cannot append clouds: only one of them has ", what);
    mine.insert(mine.end(), theirs.begin(), theirs.end());
  };
  join(normals, other.normals, "normals");
  join(colors, other.colors, "colors");
  join(quality, other.quality, "quality");
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
}

void TriangleMesh::Check() const {
  CheckSized(normals, vertices.size(), "vertex normals");
  CheckSized(colors, vertices.size(), "vertex colors");
  for (std::size_t i = 0; i < vertices.size(); ++i)
    SHERD_CHECK_INPUT(vertices[i].allFinite(), "vertex ", i, " is not finite");
  const int n = static_cast<int>(vertices.size());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      SHERD_CHECK_INPUT(triangles[t][k] >= 0 && triangles[t][k] < n, "triangle ", t,
                        " refers to vertex ", triangles[t][k], " of ", n);
}

BoundingBox TriangleMesh::Bounds() const {
  BoundingBox b;
  for (const auto& p : vertices) b.Extend(p.cast<double>());
  return b;
}

void TriangleMesh::ComputeVertexNormals() {
  std::vector<Eigen::Vector3d> acc(vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = vertices[t[0]].cast<double>();
    const Eigen::Vector3d n =
        (vertices[t[1]].cast<double>() - a).cross(vertices[t[2]].cast<double>() - a);
    for (int k = 0; k < 3; ++k) acc[t[k]] += n;  // |n| = 2 area: area weighting
  }
  normals.resize(vertices.size());
  for (std::size_t i = 0; i < acc.size(); ++i) {
    const double len = acc[i].norm();
    normals[i] = len > 0 ? Eigen::Vector3f((acc[i] / len).cast<float>()) : Eigen::Vector3f::UnitZ();
  }
}

double TriangleMesh::SurfaceArea() const {
  double area = 0;
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = vertices[t[0]].cast<double>();
    area += 0.5 * (vertices[t[1]].cast<double>() - a).cross(vertices[t[2]].cast<double>() - a).norm();
  }
  return area;
}

PointCloud TriangleMesh::ToPointCloud() const {
  PointCloud c;
  c.positions = vertices;
  c.normals = normals;
  c.colors = colors;
  return c;
}

void TriangleMesh::Append(const TriangleMesh& other) {
  const bool was_empty = vertices.empty();
  SHERD_CHECK_INPUT(was_empty || normals.empty() == other.normals.empty(),
                    "cannot append meshes: only one of them has normals");
  SHERD_CHECK_INPUT(was_empty || colors.empty() == other.colors.empty(),
                    "cannot append meshes: only one of them has colors");
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  normals.insert(normals.end(), other.normals.begin(), other.normals.end());
  colors.insert(colors.end(), other.colors.begin(), other.colors.end());
  for (const auto& t : other.triangles) triangles.push_back(t + Eigen::Vector3i::Constant(offset));
}

Eigen::Vector3d Centroid(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : points) sum += p.cast<double>();
  return points.empty() ? sum : Eigen::Vector3d(sum / double(points.size()));
}

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) {
  // Voronoi regions of the vertices, then of the edges, else the face.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace sherd
