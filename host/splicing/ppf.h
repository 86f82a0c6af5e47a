// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Point pair features and pose voting (Drost, Ulrich, Navab & Ilic, CVPR 2010). Every
// pair of oriented model points within reach is hashed by
//   F(m1, m2) = (|d|, angle(n1, d), angle(n2, d), angle(n1, n2)),  d = m2 - m1,
// quantised. A scene pair with the same F votes, in a small accumulator per scene reference
// point, for the model point it corresponds to and the turn alpha about the normal that
// aligns the pairs; each accumulator's peak is a pose. Poses that agree are clustered and
// their votes summed. Unlike per-point descriptors, nothing is averaged over a
// neighbourhood, so a narrow face -- a break across a thin vessel wall -- keeps its detail.

#include <cstdint>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/transform.h"

namespace sherd {

class KnnIndex;

struct PpfOptions {
  double distance_step_mm = 2;
  double angle_step_deg = 12;
  double max_distance_mm = 30;   // pairs farther apart are not used
  int reference_stride = 3;      // every n-th scene point is a reference
  int poses = 8;                 // clusters returned, most votes first
  double cluster_rotation_deg = 8, cluster_translation_mm = 4;
  // A feature more than this many pairs per model point share is not voted with: the whole
  // surface has it, so it tells no pose (ppf.cc, DropCommonKeys).
  double max_key_share = 2;
  void Check() const;
};

struct PoseVote {
  Rigid3d scene_from_model = Rigid3d::Identity();
  double votes = 0;
};

class PpfModel {
 public:
  // The model needs unit normals.
  PpfModel(const PointCloud& model, const PpfOptions& options);
  // Poses of the model in the scene (which needs unit normals), best first.
  std::vector<PoseVote> Match(const PointCloud& scene) const;
  std::size_t pairs() const { return point_.size(); }
  std::size_t dropped_pairs() const { return dropped_; }  // of features too common to vote

 private:
  struct Accumulator;
  // Reference point r's votes; false if its peak has too few.
  bool Vote(const PointCloud& scene, const KnnIndex& index, std::uint32_t r, Accumulator* acc, PoseVote* out) const;
  PointCloud model_;
  PpfOptions options_;
  // The model's pairs sorted by key, as two arrays (the voting loop reads only these):
  // [first_[key], first_[key + 1]) holds a key's entries, a lookup instead of a binary
  // search for every scene pair.
  std::vector<std::uint32_t> point_;  // the pair's first model point
  std::vector<float> alpha_;          // its angle about that point's normal
  std::vector<std::uint32_t> first_;
  std::size_t dropped_ = 0;
};

}  // namespace sherd
