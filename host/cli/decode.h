// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// `sherd decode RAW_DIR --calibration FILE --out view.ply`: re-processes a raw capture on
// the host with the device's own pipeline, so it gives the same cloud.

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/sl/view_pipeline.h"

namespace sherd {

nlohmann::json DecodeRawFolder(const std::filesystem::path& raw_dir, const std::filesystem::path& calibration,
                               const std::filesystem::path& out, int camera = 0, const ViewOptions& options = {});

}  // namespace sherd
