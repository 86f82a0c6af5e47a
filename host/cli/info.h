// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd info FILE`: what a point cloud or mesh file holds.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace sherd {

struct InfoOptions {
  bool drop_nonfinite = false;
};

// Reads and validates the whole file. Throws InputError naming the file and the fault.
nlohmann::json FileInfo(const std::filesystem::path& path, const InfoOptions& options = {});
std::string FormatInfo(const nlohmann::json& info);

}  // namespace sherd
