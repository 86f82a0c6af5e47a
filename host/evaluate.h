// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd evaluate OUT/assembly.json --truth DIR/truth.json`: an assembly against the truth
// of a fracture set, with the Breaking Bad benchmark's metrics (Sellan et al., NeurIPS
// 2022) in millimetres and the papers' own.
//
// An assembly's frame is arbitrary, so each component is first brought into the
// original's frame: by the motion that puts the most of its pieces right (each piece
// proposes one), refitted by least squares over those pieces' points, so that one
// misplaced piece does not tilt the others. Then, per fragment i with
// points X_i (its file's):
//   rotation error       angle of R_true^T R_placed (geodesic, degrees)
//   translation error    | placed centroid - true centroid |, mm
//   part chamfer         symmetric mean nearest-neighbour distance, placed X_i vs true X_i
// and, over the set:
//   RMSE(R), RMSE(T)     root mean squares of the above over all true fragments (a
//                        fragment not placed counts as 180 deg and as the object's size)
//   part accuracy        share of true fragments whose part chamfer is under the threshold
//                        (Breaking Bad: 0.01 of a unit-normalised object; here 1 % of the
//                        original's bounding-box diagonal unless given)
//   shape chamfer        the same symmetric mean over the union of placed vs true pieces
//   splicing error       paper 000's figure: the mean distance between where the points on
//                        the breaks are put and where they belong, mm
//   adjacency            precision and recall of the matches the assembly used against
//                        the true neighbours; retrieval mAP of every fragment's ranking of
//                        the others by match score (paper 000, Table 2)
//   intruders            how many were excluded, and how many true fragments were

#include <filesystem>
#include <nlohmann/json.hpp>

namespace sherd {

struct EvaluateOptions {
  double part_threshold_mm = 0;  // 0: 1 % of the original's bounding-box diagonal
  int points_per_fragment = 5000;
  void Check() const;
};

// Fragment files are found as the assembly names them, else beside truth.json.
nlohmann::json EvaluateAssembly(const std::filesystem::path& assembly_json, const std::filesystem::path& truth_json,
                                const EvaluateOptions& options = {});

}  // namespace sherd
