// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// k-nearest-neighbour and radius queries over a point set (nanoflann's k-d tree).
// The index keeps a reference to the points: they must outlive it and not move.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace sherd {

class KnnIndex {
 public:
  explicit KnnIndex(const std::vector<Eigen::Vector3f>& points, int leaf_size = 16);
  ~KnnIndex();
  KnnIndex(const KnnIndex&) = delete;
  KnnIndex& operator=(const KnnIndex&) = delete;

  std::size_t size() const;
  // The k nearest points, nearest first; fewer if the set is smaller. Squared distances.
  void Knn(const Eigen::Vector3f& query, int k, std::vector<std::uint32_t>* indices,
           std::vector<float>* sq_distances) const;
  // All points within `radius`, nearest first; in no set order when `nearest_first` is
  // false, which spares sorting the answer (most of a large query's cost).
  void Radius(const Eigen::Vector3f& query, float radius, std::vector<std::uint32_t>* indices,
              std::vector<float>* sq_distances, bool nearest_first = true) const;
  // The nearest point's index and squared distance (the set must not be empty).
  std::uint32_t Nearest(const Eigen::Vector3f& query, float* sq_distance = nullptr) const;
  // The nearest point closer than sqrt(max_sq_distance), or false if there is none. The
  // bound prunes the search from the start, so a query with nothing near returns early.
  bool NearestWithin(const Eigen::Vector3f& query, float max_sq_distance, std::uint32_t* index,
                     float* sq_distance) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sherd
