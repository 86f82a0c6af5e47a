// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd align SRC.ply TGT.ply [--init T.json] --out T.json`: pairwise fine registration
// (point-to-plane ICP, host/registration/icp.h). T.json holds "target_from_source" (16 numbers,
// row-major) and the fit's figures; --init takes the same file (or a bare array of 16).

#include <filesystem>
#include <string>
#include <nlohmann/json.hpp>

#include "common/io/transform_file.h"
#include "host/registration/icp.h"

namespace sherd {

// What `sherd align` did; ToJson() is the transform file it writes (docs/formats.md).
struct AlignReport {
  std::filesystem::path source, target;
  IcpResult icp;
  bool target_normals_estimated = false;  // the target file had none
  nlohmann::json ToJson() const;
};

// Throws Error when ICP fails (too few pairs); a fit that did not converge is reported so.
AlignReport AlignFiles(const std::filesystem::path& source, const std::filesystem::path& target, const Rigid3d& init,
                       const IcpOptions& options, const std::filesystem::path& out);

}  // namespace sherd
