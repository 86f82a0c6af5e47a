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

nlohmann::json AlignFiles(const std::filesystem::path& source, const std::filesystem::path& target,
                          const Rigid3d& init, const IcpOptions& options, const std::filesystem::path& out);

}  // namespace sherd
