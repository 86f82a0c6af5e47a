// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Transform files (docs/formats.md): JSON with "target_from_source" (16 numbers, row-major,
// or 4 rows of 4), or the bare matrix alone. `sherd align` writes them and reads --init.

#include <filesystem>
#include <string>

#include "common/geometry/transform.h"

namespace sherd {

// Reads a transform file; throws InputError naming the file and what is wrong.
Rigid3d ReadTransformFile(const std::filesystem::path& file);
// The same from the file's text; `name` is what errors call it.
Rigid3d ParseTransformFile(const std::string& text, const std::string& name);

}  // namespace sherd
