// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/view_pipeline.h"

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/image_io.h"
#include "common/io/ply.h"

namespace sherd {
namespace fs = std::filesystem;

ViewResult ProcessView(const PatternSet& set, const std::vector<cv::Mat>& frames, int bits, const Triangulator& tri,
                       const ViewOptions& o) {
  ViewResult r;
  ProcessView(set, frames, bits, tri, o, &r);
  return r;
}

void ProcessView(const PatternSet& set, const std::vector<cv::Mat>& frames, int bits, const Triangulator& tri,
                 const ViewOptions& o, ViewResult* out) {
  Decode(set, frames, bits, o.decode, &out->decoded);
  tri.Triangulate(out->decoded, o.triangulate, &out->map);
}

nlohmann::json RawManifest(const PatternSet& set, int bits, const std::vector<std::string>& files) {
  nlohmann::json m = set.Manifest();
  m["bits"] = bits;
  m["frames"] = files;
  return m;
}

RawView ReadRawView(const fs::path& dir) {
  const fs::path manifest_path = dir / "patterns.json";
  const auto bytes = ReadFileBytes(manifest_path);
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(Cat(manifest_path.string(), ": not valid JSON: ", e.what()));
  }
  RawView raw;
  raw.set = PatternSet::FromManifest(m, manifest_path.string());
  SHERD_CHECK_INPUT(m.contains("bits") && m["bits"].is_number_integer(), manifest_path.string(), ": missing 'bits'");
  raw.bits = m["bits"].get<int>();
  SHERD_CHECK_INPUT(m.contains("frames") && m["frames"].is_array() && m["frames"].size() == raw.set.frames.size(),
                    manifest_path.string(), ": 'frames' must list one file per pattern (", raw.set.frames.size(), ")");
  for (const auto& f : m["frames"]) {
    SHERD_CHECK_INPUT(f.is_string(), manifest_path.string(), ": frame names must be strings");
    const fs::path file = dir / f.get<std::string>();
    cv::Mat img = ReadImage(file);
    SHERD_CHECK_INPUT(img.channels() == 1 && (img.depth() == CV_8U || img.depth() == CV_16U), file.string(),
                      ": a frame must be 8- or 16-bit greyscale");
    if (!raw.frames.empty())
      SHERD_CHECK_INPUT(img.size() == raw.frames[0].size(), file.string(), ": is ", img.cols, "x", img.rows,
                        ", the first frame is ", raw.frames[0].cols, "x", raw.frames[0].rows);
    raw.frames.push_back(img);
  }
  return raw;
}

namespace {
PlyWriteOptions ViewPlyOptions() {
  PlyWriteOptions o;
  o.comments = {"sherd view: camera frame, millimetres", "quality: amplitude of the phase signal, 8-bit grey levels"};
  return o;
}
}  // namespace

std::string ViewCloudBytes(const PointCloud& cloud) { return SerializePly(cloud, {}, ViewPlyOptions()); }

void WriteViewCloud(const fs::path& path, const PointCloud& cloud) { WritePly(path, cloud, ViewPlyOptions()); }

}  // namespace sherd
