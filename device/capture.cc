// SPDX-License-Identifier: GPL-3.0-or-later
#include "device/capture.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/base/error.h"
#include "common/base/file_util.h"
#include "common/io/image_io.h"
#include "common/io/ply.h"
#include "common/io/session_file.h"
#include "common/sl/calibration.h"
#include "device/pattern_capture.h"
#include "device/rig.h"

namespace sherd {
namespace fs = std::filesystem;
using nlohmann::json;

void CaptureOptions::Check() const {
  SHERD_CHECK_INPUT(!out.empty(), "--out is required");
  SHERD_CHECK_INPUT(std::isfinite(angle_deg), "--angle-deg must be a number");
  rig.Check();
}

std::vector<cv::Mat> ReadPatternFolder(const fs::path& dir, int w, int h, std::vector<std::string>* names) {
  SHERD_CHECK_INPUT(fs::is_directory(dir), dir.string(), ": not a directory of pattern images");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".png") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  SHERD_CHECK_INPUT(!files.empty(), dir.string(), ": holds no .png patterns");
  std::vector<cv::Mat> out;
  for (const auto& f : files) {
    cv::Mat m = ReadImage(f);
    if (m.channels() == 3) cv::extractChannel(m, m, 1);
    SHERD_CHECK_INPUT(m.channels() == 1, f.string(), ": pattern must be greyscale");
    SHERD_CHECK_INPUT(m.cols == w && m.rows == h, f.string(), ": pattern is ", m.cols, "x", m.rows,
                      " but the projector is ", w, "x", h);
    out.push_back(m);
    if (names) names->push_back(f.filename().string());
  }
  return out;
}

namespace {

// The true surface seen by the view: a float point map, the object's points as PLY (for
// MeshLab), and the label image.
json WriteTruth(const fs::path& session, const ViewTrace& tr, const Rigid3d& camera_from_object, int view) {
  fs::create_directories(session / "truth");
  const std::string stem = Cat("truth/", std::string(3 - std::min<std::size_t>(3, std::to_string(view).size()), '0'), view);
  cv::Mat map32;
  tr.points.convertTo(map32, CV_32FC3);
  WriteImage(session / (stem + "_pointmap.tiff"), map32);
  cv::Mat labels = tr.labels.clone();
  WriteImage(session / (stem + "_labels.png"), labels);
  WriteImage(session / (stem + "_lit.png"), tr.lit_mask);
  PointCloud cloud;
  long lit = 0;
  for (int y = 0; y < tr.height; ++y)
    for (int x = 0; x < tr.width; ++x) {
      if (tr.labels.at<std::uint8_t>(y, x) != 1) continue;
      const cv::Vec3d p = tr.points.at<cv::Vec3d>(y, x);
      const cv::Vec3f n = tr.normals.at<cv::Vec3f>(y, x);
      cloud.positions.emplace_back(float(p[0]), float(p[1]), float(p[2]));
      cloud.normals.emplace_back(n[0], n[1], n[2]);
      const bool is_lit = tr.lit_mask.at<std::uint8_t>(y, x) != 0;
      cloud.quality.push_back(is_lit ? 1.f : 0.f);
      lit += is_lit;
    }
  WritePly(session / (stem + ".ply"), cloud, {.comments = {"true surface of the object seen by this view, camera frame",
                                                          "quality = 1 where the projector lights it"}});
  return {{"index", view},
          {"camera_from_object", TransformToJson(camera_from_object)},
          {"points_file", stem + ".ply"},
          {"pointmap_file", stem + "_pointmap.tiff"},
          {"labels_file", stem + "_labels.png"},
          {"lit_file", stem + "_lit.png"},
          {"object_pixels", cloud.size()},
          {"lit_object_pixels", lit}};
}

}  // namespace

SessionFile CaptureView(const CaptureOptions& o) {
  o.Check();
  CreateSessionDir(o.out, "choose a new --out");
  auto rig = OpenRig(o.rig, o.object);
  Camera* camera = rig->camera.get();
  Projector* projector = rig->projector.get();
  Turntable* turntable = rig->turntable.get();

  const ProjectorInfo pinfo = projector->Info();
  const bool ours = o.patterns_dir.empty();
  const bool save_raw = o.save_raw || !ours;
  std::vector<std::string> names;
  ProjectedSequence seq;
  std::vector<cv::Mat> patterns;
  if (ours) {
    seq = MakeProjectedSequence(o.rig.patterns, pinfo.width, pinfo.height);
    patterns = seq.Render();
  } else {
    patterns = ReadPatternFolder(o.patterns_dir, pinfo.width, pinfo.height, &names);
  }
  const int bits = rig->bits;
  if (save_raw) fs::create_directories(o.out / "raw" / "000");
  json ground_truth;
  const json rig_block = WriteRigFiles(*rig, o.out, &ground_truth);
  const Calibration& cal = rig->calibration;

  turntable->Home(o.rig.turntable.HomeTimeout());
  turntable->MoveTo(o.angle_deg * std::numbers::pi / 180);
  projector->Upload(patterns);
  camera->Configure(o.rig.camera);
  camera->Start();
  PatternCaptureOptions pc;
  pc.timing = o.rig.Timing();
  pc.progress = o.progress;
  std::vector<CameraFrame> captured = CapturePatterns(*camera, *projector, int(patterns.size()), pc);
  std::vector<cv::Mat> frames;
  std::vector<std::string> files;
  json frame_log = json::array();
  cv::Mat white_colour, black_colour;  // a colour camera's, for the points' hue
  for (std::size_t k = 0; k < captured.size(); ++k) {
    CameraFrame& f = captured[k];
    const std::string file = Cat(k < 10 ? "0" : "", k, ".png");
    const FrameKind kind = ours ? seq.sequence.frames.at(k).kind : FrameKind::kPhase;
    if (!f.colour.empty() && (kind == FrameKind::kWhite || kind == FrameKind::kBlack))
      (kind == FrameKind::kWhite ? white_colour : black_colour) = f.colour;
    // The white and black frames in colour when the camera gives it: `sherd decode` reads the hue from them.
    if (save_raw) WriteImage(o.out / "raw" / "000" / file, ours && !f.colour.empty() && (kind == FrameKind::kWhite ||
                                                             kind == FrameKind::kBlack) ? f.colour : f.image);
    files.push_back(file);
    frame_log.push_back({{"file", file}, {"pattern", k}, {"timestamp_ns", f.timestamp_ns}, {"sequence", f.sequence}});
    frames.push_back(std::move(f.image));
  }
  camera->Stop();
  projector->Stop();
  if (save_raw) {
    json manifest = ours ? RawManifest(seq, bits, files)
                         : json{{"format", "sherd-patterns/1"}, {"kind", "png-sequence"}, {"width", pinfo.width},
                                {"height", pinfo.height}, {"bits", bits}, {"source_files", names}, {"frames", files}};
    manifest["capture"] = frame_log;
    manifest["exposure_us"] = o.rig.camera.exposure_us;
    manifest["gain"] = o.rig.camera.gain;
    WriteFileAtomically(o.out / "raw" / "000" / "patterns.json", manifest.dump(2) + "\n");
  }

  SessionFileView view;
  view.angle_deg = turntable->Status().angle_rad * 180 / std::numbers::pi;
  view.camera = camera->Id();
  view.status = "raw";
  if (save_raw) view.extra["raw"] = "raw/000";
  if (ours) {
    ViewResult r;
    ProcessView(seq, frames, bits, Triangulator(cal), ProcessingFor(o.processing, *rig), &r);
    ApplyChroma(white_colour, black_colour, &r.map);
    WriteViewCloud(o.out / "views" / "000.ply", r.map.cloud);
    view.file = "views/000.ply";
    view.points = long(r.map.cloud.size());
    view.status = "decoded";
    view.extra["decode"] = {{"noise_dn", r.decoded.noise}, {"decoded_pixels", r.decoded.Valid()}};
  }

  if (rig->world) {
    const json truth_view = WriteTruth(o.out, rig->world->Trace(), rig->world->CameraFromObject(), 0);
    ground_truth["views"] = json::array({truth_view});
  }
  SessionFile session;
  session.rig = rig_block;
  session.patterns = ours ? seq.Manifest() : json{{"kind", "png-sequence"}, {"count", patterns.size()}};
  session.views = {view};
  session.status = "complete";
  if (!ground_truth.is_null()) session.ground_truth = SessionFileTruth::FromJson(ground_truth, "the rig's truth");
  WriteSessionFile(o.out / "session.json", session);
  return session;
}

}  // namespace sherd
