// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Images on disk (PNG 8/16 bit, TIFF float), written atomically, read with checks that
// name the file.

#include <filesystem>
#include <opencv2/core.hpp>

namespace sherd {

// Encodes by the extension of `path` (".png", ".tiff") and writes atomically.
void WriteImage(const std::filesystem::path& path, const cv::Mat& image);
// Reads unchanged (8/16 bit, or float TIFF). Throws InputError if the file is missing,
// truncated or not an image.
cv::Mat ReadImage(const std::filesystem::path& path);

}  // namespace sherd
