// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/cli/info.h"
#include "host/cli/command.h"

#include <iostream>
#include <memory>

#include <cstdio>
#include <cstring>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/obj.h"
#include "common/io/ply.h"

namespace sherd {
using nlohmann::json;

namespace {

json BoxJson(const BoundingBox& b) {
  if (b.empty) return nullptr;
  const Eigen::Vector3d s = b.Size();
  return {{"min", {b.min.x(), b.min.y(), b.min.z()}}, {"max", {b.max.x(), b.max.y(), b.max.z()}},
          {"size", {s.x(), s.y(), s.z()}}};
}

}  // namespace

json FileInfo(const std::filesystem::path& path, const InfoOptions& o) {
  const MappedFile bytes(path);
  json info = {{"file", path.string()}, {"bytes", bytes.size()}};
  PointCloud cloud;
  std::size_t triangles = 0;
  if (bytes.size() >= 3 && std::memcmp(bytes.data(), "ply", 3) == 0) {
    PlyReadOptions ro;
    ro.drop_nonfinite = o.drop_nonfinite;
    PlyData d = ParsePly(bytes.data(), bytes.size(), path.string(), ro);
    info["type"] = "ply";
    info["format"] = ToString(d.header.format);
    info["comments"] = d.header.comments;
    json elements = json::array();
    for (const auto& e : d.header.elements) {
      json props = json::array();
      for (const auto& p : e.properties)
        props.push_back(p.is_list ? Cat("list ", ToString(p.count_type), " ", ToString(p.type), " ", p.name)
                                  : Cat(ToString(p.type), " ", p.name));
      elements.push_back({{"name", e.name}, {"count", e.count}, {"properties", props}});
    }
    info["elements"] = elements;
    if (d.dropped_nonfinite) info["dropped_nonfinite"] = d.dropped_nonfinite;
    cloud = std::move(d.cloud);
    triangles = d.triangles.size();
  } else {
    TriangleMesh m = ParseObj(bytes.data(), bytes.size(), path.string());
    info["type"] = "obj";
    triangles = m.triangles.size();
    cloud = m.ToPointCloud();
  }
  info["points"] = cloud.size();
  info["triangles"] = triangles;
  info["normals"] = cloud.HasNormals();
  info["colors"] = cloud.HasColors();
  info["quality"] = cloud.HasQuality();
  info["bounding_box"] = BoxJson(cloud.Bounds());
  return info;
}

std::string FormatInfo(const json& info) {
  std::string s = Cat(info["file"].get<std::string>(), ": ");
  if (info["type"] == "ply") {
    s += Cat("PLY, ", info["format"].get<std::string>(), ", ", info["bytes"].get<std::size_t>(), " bytes\n");
    for (const auto& c : info["comments"]) s += Cat("  comment: ", c.get<std::string>(), "\n");
    for (const auto& e : info["elements"]) {
      s += Cat("  element ", e["name"].get<std::string>(), " ", e["count"].get<std::uint64_t>(), ":");
      for (const auto& p : e["properties"]) s += Cat(" [", p.get<std::string>(), "]");
      s += "\n";
    }
  } else {
    s += Cat("OBJ, ", info["bytes"].get<std::size_t>(), " bytes\n");
  }
  auto yes = [&](const char* k) { return info[k].get<bool>() ? "yes" : "no"; };
  s += Cat("  points: ", info["points"].get<std::size_t>(), " (normals ", yes("normals"), ", colours ", yes("colors"),
           ", quality ", yes("quality"), ")\n");
  s += Cat("  triangles: ", info["triangles"].get<std::size_t>(), "\n");
  if (info.contains("dropped_nonfinite"))
    s += Cat("  dropped non-finite points: ", info["dropped_nonfinite"].get<std::uint64_t>(), "\n");
  const json& b = info["bounding_box"];
  if (!b.is_null()) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "  bounding box: min (%.4f, %.4f, %.4f)  max (%.4f, %.4f, %.4f)  size (%.4f, %.4f, %.4f)\n",
                  b["min"][0].get<double>(), b["min"][1].get<double>(), b["min"][2].get<double>(),
                  b["max"][0].get<double>(), b["max"][1].get<double>(), b["max"][2].get<double>(),
                  b["size"][0].get<double>(), b["size"][1].get<double>(), b["size"][2].get<double>());
    s += buf;
  }
  return s;
}

}  // namespace sherd

namespace sherd::cli {

Runner AddInfo(CLI::App& sub) {
  struct Args {
    std::vector<std::string> files;
    bool json = false;
    InfoOptions options;
  };
  auto a = std::make_shared<Args>();
  sub.add_option("FILE", a->files, "PLY or OBJ files")->required()->check(CLI::ExistingFile);
  sub.add_flag("--json", a->json, "print JSON instead of text");
  sub.add_flag("--drop-nonfinite", a->options.drop_nonfinite, "drop points with NaN or infinite values instead of failing");
  return [a](const Context&) {
    for (const auto& f : a->files) {
      const auto j = FileInfo(f, a->options);
      std::cout << (a->json ? j.dump(2) + "\n" : FormatInfo(j));
    }
    return 0;
  };
}

}  // namespace sherd::cli
