// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// From a captured sequence to a partial cloud: the one code path shared by the device
// (on-line, frames in memory) and the host (`sherd decode`, frames from raw PNGs), so both
// give the same cloud for the same images.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "common/sl/calibration.h"
#include "common/sl/decode.h"
#include "common/sl/patterns.h"
#include "common/sl/projected_sequence.h"
#include "common/sl/triangulate.h"

namespace sherd {

struct ViewOptions {
  DecodeOptions decode;
  TriangulateOptions triangulate;
};

struct ViewResult {
  DecodedView decoded;
  PointMap map;
};

ViewResult ProcessView(const PatternSet& set, const std::vector<cv::Mat>& frames, int bits, const Triangulator& tri,
                       const ViewOptions& options = {});
// The same into `out`, reusing its buffers from the previous view.
void ProcessView(const PatternSet& set, const std::vector<cv::Mat>& frames, int bits, const Triangulator& tri,
                 const ViewOptions& options, ViewResult* out);
// Any sequence a rig projects: its own by its own decoder, any other by the general one.
void ProcessView(const ProjectedSequence& sequence, const std::vector<cv::Mat>& frames, int bits,
                 const Triangulator& tri, const ViewOptions& options, ViewResult* out);

// A raw capture folder: patterns.json (the sequence's manifest, the camera's bit depth
// and the frame files, relative to the folder) and the frames, made grey.
struct RawView {
  ProjectedSequence sequence;  // every frame described; `own` for "sherd-patterns/1"
  int bits = 8;
  std::vector<cv::Mat> frames;
  // The camera's exposure and gain, when the manifest gives them (0: as calibrated): the
  // colours scale by them against the calibration's radiometry.
  double exposure_us = 0, gain = 1;
  // A colour camera's white and black frames as they were (BGR, the files' depth), empty for
  // grey files: the points' chroma, on top of the albedo the grey frames give.
  cv::Mat white_colour, black_colour;
};
// `manifest` defaults to dir/patterns.json; frame files are relative to `dir`. Refuses a
// sequence that cannot be decoded before reading its frames. Throws InputError naming the
// manifest or the frame file at fault.
RawView ReadRawView(const std::filesystem::path& dir, const std::filesystem::path& manifest = {});
// Decodes and triangulates a raw folder.
ViewResult ProcessRawView(const RawView& raw, const Triangulator& tri, const ViewOptions& options = {});
// The manifest for a raw folder; `files` are the frame file names in sequence order.
nlohmann::json RawManifest(const PatternSet& set, int bits, const std::vector<std::string>& files);
nlohmann::json RawManifest(const ProjectedSequence& sequence, int bits, const std::vector<std::string>& files);

// A colour camera's hue on each point of `map`: the white frame less the black (BGR, either
// depth; the black may be empty), per channel, scaled so its BT.601 luma is the point's
// albedo. Nothing happens without a white frame's colour or without point colours.
void ApplyChroma(const cv::Mat& white_bgr, const cv::Mat& black_bgr, PointMap* map);

// Writes a view's cloud (camera frame, normals, quality = phase SNR) atomically.
void WriteViewCloud(const std::filesystem::path& path, const PointCloud& cloud);
// The same file's bytes, for a caller that writes them itself.
std::string ViewCloudBytes(const PointCloud& cloud);

}  // namespace sherd
