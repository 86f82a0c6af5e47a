// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/view_pipeline.h"

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/image_io.h"
#include "common/io/ply.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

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

namespace {

nlohmann::json ReadManifest(const fs::path& path) {
  const auto bytes = ReadFileBytes(path);
  try {
    return nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(Cat(path.string(), ": not valid JSON: ", e.what()));
  }
}

// Where a white or black frame's colour is kept, if its file has colour.
cv::Mat* KeepColour(FrameKind kind, RawView* raw) {
  return kind == FrameKind::kWhite ? &raw->white_colour : kind == FrameKind::kBlack ? &raw->black_colour : nullptr;
}

// Colour frames become grey (OpenCV's BGR order, ITU-R BT.601 weights), keeping the depth;
// `colour`, if given, keeps the frame's BGR.
cv::Mat ReadFrame(const fs::path& file, cv::Mat* colour = nullptr) {
  cv::Mat img = ReadImage(file);
  SHERD_CHECK_INPUT(img.depth() == CV_8U || img.depth() == CV_16U, file.string(), ": a frame must be 8 or 16 bit");
  if (img.channels() == 3 || img.channels() == 4) {
    cv::Mat grey;
    cv::cvtColor(img, grey, img.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    if (colour && img.channels() == 4) cv::cvtColor(img, *colour, cv::COLOR_BGRA2BGR);
    else if (colour) *colour = img;
    return grey;
  }
  SHERD_CHECK_INPUT(img.channels() == 1, file.string(), ": has ", img.channels(), " channels");
  return img;
}

}  // namespace

nlohmann::json RawManifest(const ProjectedSequence& seq, int bits, const std::vector<std::string>& files) {
  if (seq.own) return RawManifest(*seq.own, bits, files);
  SHERD_CHECK_INPUT(files.size() == seq.size(), "a raw folder needs one file per frame (", seq.size(), ")");
  Sequence s = seq.sequence;
  for (std::size_t k = 0; k < files.size(); ++k) s.frames[k].file = files[k];
  nlohmann::json m = s.ToJson();
  m["bits"] = bits;
  return m;
}

RawView ReadRawView(const fs::path& dir, const fs::path& manifest) {
  const fs::path manifest_path = manifest.empty() ? dir / "patterns.json" : manifest;
  const nlohmann::json m = ReadManifest(manifest_path);
  const std::string where = manifest_path.string();
  RawView raw;
  raw.sequence = ProjectedSequence::FromManifest(m, where);
  const bool own = raw.sequence.own.has_value();
  if (own)
    SHERD_CHECK_INPUT(m.contains("frames") && m["frames"].is_array() && m["frames"].size() == raw.sequence.size(),
                      where, ": 'frames' must list one file per pattern (", raw.sequence.size(), ")");
  for (std::size_t k = 0; k < raw.sequence.size(); ++k) {
    const std::string& name = raw.sequence.sequence.frames[k].file;
    SHERD_CHECK_INPUT(!name.empty(), where, ": frame ", k, " names no file");
    cv::Mat img = ReadFrame(dir / name, KeepColour(raw.sequence.sequence.frames[k].kind, &raw));
    if (!raw.frames.empty())
      SHERD_CHECK_INPUT(img.size() == raw.frames[0].size() && img.depth() == raw.frames[0].depth(),
                        (dir / name).string(), ": is ", img.cols, "x", img.rows, img.depth() == CV_8U ? " 8" : " 16",
                        "-bit, the first frame is ", raw.frames[0].cols, "x", raw.frames[0].rows,
                        raw.frames[0].depth() == CV_8U ? " 8" : " 16", "-bit");
    raw.frames.push_back(std::move(img));
  }
  const int depth_bits = raw.frames[0].depth() == CV_8U ? 8 : 16;
  SHERD_CHECK_INPUT(own || !m.contains("bits") || m["bits"].is_number_integer(), where, ": 'bits' must be an integer");
  raw.bits = m.contains("bits") ? m["bits"].get<int>() : depth_bits;
  SHERD_CHECK_INPUT(raw.bits >= 8 && raw.bits <= depth_bits, where, ": bits ", raw.bits, " does not fit ", depth_bits,
                    "-bit frames");
  for (const char* key : {"exposure_us", "gain"})
    SHERD_CHECK_INPUT(!m.contains(key) || (m[key].is_number() && m[key].get<double>() > 0), where, ": '", key,
                      "' must be a positive number");
  raw.exposure_us = m.value("exposure_us", 0.0);
  raw.gain = m.value("gain", 1.0);
  return raw;
}

void ProcessView(const ProjectedSequence& seq, const std::vector<cv::Mat>& frames, int bits, const Triangulator& tri,
                 const ViewOptions& o, ViewResult* out) {
  if (seq.own) return ProcessView(*seq.own, frames, bits, tri, o, out);
  SHERD_CHECK_INPUT(seq.plan.column.present, "the sequence has no column code or phase: it cannot be triangulated");
  seq.Decode(frames, bits, o.decode, &out->decoded);
  tri.Triangulate(out->decoded, o.triangulate, &out->map);
}

void ApplyChroma(const cv::Mat& white_bgr, const cv::Mat& black_bgr, PointMap* map) {
  if (white_bgr.empty() || map->cloud.colors.empty()) return;
  SHERD_CHECK_INPUT(white_bgr.type() == CV_8UC3 || white_bgr.type() == CV_16UC3, "colour: the white frame must be BGR");
  SHERD_CHECK_INPUT(white_bgr.size() == map->index.size(), "colour: the white frame is not the camera's size");
  cv::Mat light, unclipped;
  white_bgr.convertTo(light, CV_32FC3);
  // A channel clipped at full scale has lost its share: such a pixel keeps its grey.
  const double full = white_bgr.depth() == CV_16U ? 65535 : 255;
  cv::inRange(white_bgr, cv::Scalar::all(0), cv::Scalar::all(full - 1), unclipped);
  if (!black_bgr.empty() && black_bgr.size() == light.size() && black_bgr.type() == white_bgr.type()) {
    cv::Mat black;
    black_bgr.convertTo(black, CV_32FC3);
    light -= black;
  }
  const float floor = white_bgr.depth() == CV_16U ? 256.f : 1.f;  // too dark to tell a hue: the grey stays
  for (int y = 0; y < light.rows; ++y)
    for (int x = 0; x < light.cols; ++x) {
      const int i = map->index.at<int>(y, x);
      if (i < 0 || !unclipped.at<std::uint8_t>(y, x)) continue;
      const cv::Vec3f bgr = light.at<cv::Vec3f>(y, x);
      const double lum = 0.114 * bgr[0] + 0.587 * bgr[1] + 0.299 * bgr[2];
      if (!(lum > floor)) continue;
      Rgb& c = map->cloud.colors[std::size_t(i)];
      const double grey = c[0];
      for (int k = 0; k < 3; ++k)  // Rgb is red, green, blue; the image blue, green, red
        c[std::size_t(k)] = std::uint8_t(std::lround(std::clamp(grey * bgr[2 - k] / lum, 0.0, 255.0)));
    }
}

ViewResult ProcessRawView(const RawView& raw, const Triangulator& tri, const ViewOptions& options) {
  ViewResult r;
  ViewOptions o = options;
  if (raw.exposure_us > 0) o.triangulate.exposure_ratio = ExposureRatio(tri.radiometry(), raw.exposure_us, raw.gain);
  ProcessView(raw.sequence, raw.frames, raw.bits, tri, o, &r);
  ApplyChroma(raw.white_colour, raw.black_colour, &r.map);
  return r;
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
