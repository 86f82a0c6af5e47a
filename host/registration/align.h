// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd align SRC.ply TGT.ply [--init T.json | --global] --out T.json`: pairwise fine
// registration (point-to-plane ICP, host/registration/icp.h), from a start given or, with
// --global, from global registration (the multiway search of multiway.h on the pair, for a
// start far from the truth). T.json holds "target_from_source" (16 numbers, row-major) and
// the fit's figures; --init takes the same file (or a bare array of 16). A fit that failed
// (too few pairs, not converged, or pairing less than min_fitness of the source) is an
// outcome: reported with its figures, and no file is written.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "common/io/transform_file.h"
#include "host/registration/icp.h"
#include "host/registration/multiway.h"

namespace sherd {

struct AlignOptions {
  IcpOptions icp;
  // No start: the pair registered globally, the fine ICP then at the data's own scale
  // (its point spacing), not at icp's distances.
  bool global = false;
  double min_fitness = 0.3;  // a fit pairing less of the source is a failure
  void Check() const;
};

// What `sherd align` did; ToJson() is the transform file it writes (docs/formats.md).
struct AlignReport {
  std::filesystem::path source, target;
  IcpResult icp;
  bool target_normals_estimated = false;  // the target file had none
  std::optional<MultiwayResult> global;   // with --global
  std::string failure;                    // why the fit is not to be used (empty if it is)
  bool ok() const { return failure.empty(); }
  nlohmann::json ToJson() const;
};

// Throws InputError for unreadable inputs; a failed fit is reported (failure), `out` is
// then not written.
AlignReport AlignFiles(const std::filesystem::path& source, const std::filesystem::path& target, const Rigid3d& init,
                       const AlignOptions& options, const std::filesystem::path& out);

}  // namespace sherd
