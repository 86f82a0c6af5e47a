// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Wavefront OBJ meshes: v (with optional per-vertex colour), vn, f in all index forms
// (v, v/vt, v//vn, v/vt/vn, negative = relative), polygons split into fans. Materials and
// texture coordinates are ignored.

#include <filesystem>
#include <string>

#include "common/geometry/geometry.h"

namespace sherd {

TriangleMesh ParseObj(const char* data, std::size_t size, const std::string& name);
TriangleMesh ReadObj(const std::filesystem::path& path);
void WriteObj(const std::filesystem::path& path, const TriangleMesh& mesh);

// PLY or OBJ, chosen by the file's first bytes rather than its extension.
TriangleMesh ReadMesh(const std::filesystem::path& path);
PointCloud ReadPointCloud(const std::filesystem::path& path, bool drop_nonfinite = false);

}  // namespace sherd
