// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Exact distance from points to a triangle mesh: the ground truth every accuracy figure
// (scan, registration, splicing) is measured against. An Embree BVH prunes the triangles
// by a shrinking query sphere; the candidates are tested exactly in double.

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

struct SurfaceErrorStats {
  long points = 0;
  double rms_mm = 0, mean_mm = 0, max_mm = 0;
  long beyond = 0;  // points farther than the threshold asked for
};

class MeshDistance {
 public:
  explicit MeshDistance(const TriangleMesh& mesh);
  ~MeshDistance();
  MeshDistance(MeshDistance&&) noexcept;
  MeshDistance& operator=(MeshDistance&&) noexcept;

  // Distance from p to the nearest point of the mesh (written to *closest if given);
  // +infinity if nothing lies within max_mm. Thread-safe.
  double Distance(const Eigen::Vector3d& p, double max_mm = 1e30, Eigen::Vector3d* closest = nullptr) const;
  // Distances of many points, in parallel.
  std::vector<double> Distances(const std::vector<Eigen::Vector3f>& points, double max_mm = 1e30) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// RMS, mean and max of the distances, and how many exceed `threshold_mm`.
SurfaceErrorStats SummariseErrors(const std::vector<double>& distances, double threshold_mm);

}  // namespace sherd
