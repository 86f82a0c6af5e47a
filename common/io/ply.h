// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// PLY reading and writing (docs/formats.md). The reader takes ASCII, binary little- and
// big-endian, any scalar type for any property, the property names that MeshLab,
// CloudCompare, Open3D and PCL write, and skips elements it does not use. It never trusts
// the header: counts are checked against the bytes that actually follow before anything
// is allocated, and every error names the file and the element, line or byte at fault.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };
enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

const char* ToString(PlyFormat f);
const char* ToString(PlyType t);

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  // item type for a list
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;
  std::vector<PlyElement> elements;
  std::vector<std::string> comments;  // "comment" and "obj_info" lines
  std::size_t body_offset = 0;        // byte offset of the first body byte
  const PlyElement* Find(const std::string& name) const;
};

struct PlyReadOptions {
  // Non-finite coordinates, normals or quality are an error by default; with this set the
  // points holding them are dropped instead (PCL writes NaN for empty pixels of organised
  // clouds). Not allowed for files with faces, whose indices would shift.
  bool drop_nonfinite = false;
};

struct PlyData {
  PlyHeader header;
  PointCloud cloud;                          // the vertex element
  std::vector<Eigen::Vector3i> triangles;    // faces, polygons split into fans
  std::uint64_t dropped_nonfinite = 0;
};

// Parses only the header. Throws InputError naming the file and header line.
PlyHeader ReadPlyHeader(const std::filesystem::path& path);
// Parses a PLY held in memory; `name` is used in messages (the file's path).
PlyData ParsePly(const char* data, std::size_t size, const std::string& name,
                 const PlyReadOptions& options = {});
PlyData ReadPly(const std::filesystem::path& path, const PlyReadOptions& options = {});

struct PlyWriteOptions {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;
  bool double_precision = false;  // write x y z (and normals) as double
  std::vector<std::string> comments;
};

// Serialises to bytes; `triangles` may be empty (a point cloud).
std::string SerializePly(const PointCloud& cloud, const std::vector<Eigen::Vector3i>& triangles,
                         const PlyWriteOptions& options = {});
// Write atomically (temporary name, then rename).
void WritePly(const std::filesystem::path& path, const PointCloud& cloud,
              const PlyWriteOptions& options = {});
void WritePly(const std::filesystem::path& path, const TriangleMesh& mesh,
              const PlyWriteOptions& options = {});

}  // namespace sherd
