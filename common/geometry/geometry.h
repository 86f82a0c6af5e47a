// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Plain value types for point clouds and triangle meshes. Positions are float
// millimetres: float resolves 25 nm at 400 mm, far below any scanner's noise, and halves
// memory and bandwidth. Optional attributes are either empty or sized like positions.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sherd {

using Rgb = std::array<std::uint8_t, 3>;

struct BoundingBox {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(0);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(0);
  bool empty = true;
  void Extend(const Eigen::Vector3d& p);
  Eigen::Vector3d Size() const { return empty ? Eigen::Vector3d::Zero() : Eigen::Vector3d(max - min); }
};

struct PointCloud {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // unit length, or empty
  std::vector<Rgb> colors;               // or empty
  std::vector<float> quality;            // per-point confidence, or empty

  std::size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  bool HasNormals() const { return !normals.empty(); }
  bool HasColors() const { return !colors.empty(); }
  bool HasQuality() const { return !quality.empty(); }
  // Throws InputError if an attribute is neither empty nor sized like positions, or a
  // position is not finite.
  void Check() const;
  BoundingBox Bounds() const;
  // Appends point i of `other`; attributes must be present in both or in neither.
  void Append(const PointCloud& other);
};

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;  // vertex indices, counter-clockwise = outward
  std::vector<Eigen::Vector3f> normals;    // per vertex, or empty
  std::vector<Rgb> colors;                 // per vertex, or empty

  bool empty() const { return triangles.empty(); }
  // Throws InputError on out-of-range indices, non-finite vertices or mis-sized attributes.
  void Check() const;
  BoundingBox Bounds() const;
  // Area-weighted per-vertex normals from the triangles.
  void ComputeVertexNormals();
  double SurfaceArea() const;
  // The vertices (with their attributes) as a point cloud.
  PointCloud ToPointCloud() const;
  void Append(const TriangleMesh& other);
};

// The mean of the points (the origin for none), summed in double.
Eigen::Vector3d Centroid(const std::vector<Eigen::Vector3f>& points);

// The point of triangle (a, b, c) nearest to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c);

}  // namespace sherd
