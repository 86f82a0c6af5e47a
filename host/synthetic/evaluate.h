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
#include <string>
#include <vector>

namespace sherd {

struct EvaluateOptions {
  double part_threshold_mm = 0;  // 0: 1 % of the original's bounding-box diagonal
  int points_per_fragment = 5000;
  void Check() const;
};

struct FragmentEvaluation {
  std::string name;
  bool placed = false;
  int component = -1;
  double rotation_error_deg = 0, translation_error_mm = 0, part_chamfer_mm = 0, splicing_error_mm = 0;
  bool accurate = false;  // part chamfer under the threshold
};

struct Evaluation {
  int fragments = 0, placed = 0;
  double rotation_rmse_deg = 0, translation_rmse_mm = 0;
  double part_accuracy = 0, part_threshold_mm = 0;
  double shape_chamfer_mm = 0, splicing_error_mm = 0;
  double adjacency_precision = 0, adjacency_recall = 0;
  double retrieval_map = 0, retrieval_map_kmeans = 0;
  int intruders = 0, intruders_excluded = 0, true_fragments_excluded = 0;
  std::vector<FragmentEvaluation> per_fragment;  // in truth.json's order
  nlohmann::json ToJson() const;                  // what `sherd evaluate --json` prints
};

// Fragment files are found as the assembly names them, else beside truth.json. Throws
// InputError naming both files for a field missing or of the wrong type.
Evaluation EvaluateAssembly(const std::filesystem::path& assembly_json, const std::filesystem::path& truth_json,
                            const EvaluateOptions& options = {});

}  // namespace sherd
