// SPDX-License-Identifier: GPL-3.0-or-later
// Other rigs' sequences, decoded by Sherd's general decoder beside OpenCV contrib's
// GrayCodePattern on the same frames: on the virtual rig (the amphora, against its truth),
// and on real captures of a statue (the shared data's GSoC 2015 set, when present), where
// there is no truth but coverage and time.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/structured_light.hpp>

#include "common/base/memory.h"
#include "bench/bench_util.h"
#include "common/base/error.h"
#include "common/sim/object_scene.h"
#include "common/sim/render.h"
#include "common/sl/decode.h"
#include "common/sl/projected_sequence.h"
#include "common/sl/triangulate.h"
#include "common/sl/view_pipeline.h"

namespace fs = std::filesystem;
using namespace sherd;

namespace {

struct Row {
  double seconds = 0, rms = 0, coverage = 0;
  long flying = 0;  // points over 1 mm from their pixel's true point (in the RMS too)
};

// Object pixels the projector lights, against the true point of the same pixel.
Row Measure(const VirtualRigModel& rig, const ViewTrace& t, const DecodedView& d) {
  const PointMap pm = Triangulator(rig.TrueCalibration()).Triangulate(d);
  double s2 = 0;
  long lit = 0, n = 0, flying = 0;
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x) {
      if (t.labels.at<std::uint8_t>(y, x) != std::uint8_t(SurfaceLabel::kObject) || !t.lit_mask.at<std::uint8_t>(y, x))
        continue;
      ++lit;
      const int i = pm.index.at<int>(y, x);
      if (i < 0) continue;
      const Eigen::Vector3d p = pm.cloud.positions[std::size_t(i)].cast<double>();
      const double e2 = (p - Eigen::Vector3d(t.points.at<cv::Vec3d>(y, x).val)).squaredNorm();
      s2 += e2, ++n, flying += e2 > 1;
    }
  return {0, std::sqrt(s2 / std::max(n, 1L)), double(n) / std::max(lit, 1L), flying};
}

// OpenCV's own per-pixel decoding: the shadow mask from white - black, then getProjPixel
// (which refuses a pixel whose bit and inverse differ by less than its white threshold).
// Thresholds as OpenCV's defaults: black 40, white 5.
DecodedView OpenCvDecode(const std::vector<cv::Mat>& frames, int width, int height) {
  cv::structured_light::GrayCodePattern::Params params;
  params.width = width, params.height = height;
  auto gray = cv::structured_light::GrayCodePattern::create(params);
  const std::vector<cv::Mat> seq(frames.begin(), frames.end() - 2);
  const cv::Mat &white = frames[frames.size() - 2], &black = frames.back();
  DecodedView d;
  d.width = white.cols, d.height = white.rows;
  d.u = cv::Mat(white.size(), CV_32F, cv::Scalar(NAN)), d.v = d.u.clone();
  d.modulation = cv::Mat(white.size(), CV_32F, cv::Scalar(0));
  d.flags = cv::Mat(white.size(), CV_8U, cv::Scalar(kDecodeShadow));
  for (int y = 0; y < white.rows; ++y)
    for (int x = 0; x < white.cols; ++x) {
      if (int(white.at<std::uint8_t>(y, x)) - int(black.at<std::uint8_t>(y, x)) <= 40) continue;
      cv::Point p;
      if (gray->getProjPixel(seq, x, y, p)) continue;  // true means an error
      d.u.at<float>(y, x) = float(p.x), d.v.at<float>(y, x) = float(p.y);
      d.flags.at<std::uint8_t>(y, x) = 0;
    }
  return d;
}

void Print(const char* what, std::size_t frames, const Row& r) {
  std::printf("%-40s %6zu %9.1f %9.4f %8.1f%%\n", what, frames, 1000 * r.seconds, r.rms, 100 * r.coverage);
}

// OpenCV's SinusoidalPattern, three shifts of a 64-px period (PSP): OpenCV unwraps it in
// space, to a phase known up to a constant per region. Here it is handed the sign and the
// constant that fit the truth best, which no real decoder has. Sherd refuses the three frames
// alone (they cannot say which period a pixel is in) and decodes them with OpenCV's Gray code
// added. Its frames are 0.5 + 0.5 sin(2 pi x / 64 + k 2 pi / 3): phase_rad = k 2 pi / 3 - pi / 2.
void Sinusoidal(const VirtualRigModel& rig, const ViewTrace& trace, const std::vector<cv::Mat>& gray_frames) {
  auto params = cv::makePtr<cv::structured_light::SinusoidalPattern::Params>();
  params->width = 1280, params->height = 800, params->nbrOfPeriods = 20;
  params->methodId = cv::structured_light::PSP, params->shiftValue = float(2 * CV_PI / 3);
  params->setMarkers = false, params->horizontal = false;
  auto sinusoidal = cv::structured_light::SinusoidalPattern::create(params);
  std::vector<cv::Mat> patterns, frames;
  sinusoidal->generate(patterns);
  for (std::size_t k = 0; k < patterns.size(); ++k)
    frames.push_back(RenderFrame(trace, PreparePattern(patterns[k], rig.projector), rig, 5, 100 + k));
  cv::Mat wrapped, shadow, unwrapped;
  const double t_cv = bench::BestSeconds(1, [&] {
    sinusoidal->computePhaseMap(frames, wrapped, shadow);
    sinusoidal->unwrapPhaseMap(wrapped, unwrapped, frames[0].size(), shadow);
  });
  // The oracle: sign and constant by the median over the lit object.
  std::vector<std::pair<float, float>> pairs;  // (relative, true) column
  for (int y = 0; y < trace.height; ++y)
    for (int x = 0; x < trace.width; ++x)
      if (shadow.at<std::uint8_t>(y, x) && trace.lit_mask.at<std::uint8_t>(y, x) && std::isfinite(unwrapped.at<float>(y, x)))
        pairs.emplace_back(unwrapped.at<float>(y, x) * 64 / float(2 * CV_PI), float(trace.proj_uv.at<cv::Vec2d>(y, x)[0]));
  DecodedView best;
  Row best_row{0, 1e9, 0};
  for (float sign : {1.f, -1.f}) {
    std::vector<float> offsets;
    for (auto [rel, truth] : pairs) offsets.push_back(truth - sign * rel);
    std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
    const float c = offsets.empty() ? 0 : offsets[offsets.size() / 2];
    DecodedView d;
    d.width = trace.width, d.height = trace.height;
    d.u = cv::Mat(trace.height, trace.width, CV_32F, cv::Scalar(NAN)), d.v = d.u.clone();
    d.modulation = cv::Mat(d.u.size(), CV_32F, cv::Scalar(0));
    d.flags = cv::Mat(d.u.size(), CV_8U, cv::Scalar(kDecodeShadow));
    for (int y = 0; y < trace.height; ++y)
      for (int x = 0; x < trace.width; ++x)
        if (shadow.at<std::uint8_t>(y, x) && std::isfinite(unwrapped.at<float>(y, x)))
          d.u.at<float>(y, x) = sign * unwrapped.at<float>(y, x) * 64 / float(2 * CV_PI) + c, d.flags.at<std::uint8_t>(y, x) = 0;
    const Row r = Measure(rig, trace, d);
    if (r.rms < best_row.rms) best_row = r, best = d;
  }
  best_row.seconds = t_cv;
  Print("OpenCV SinusoidalPattern, oracle offset", frames.size(), best_row);
  Sequence s{1280, 800, {}};
  for (int k = 0; k < 3; ++k)
    s.frames.push_back({"", FrameKind::kPhase, Axis::kColumn, 1, 0, false, 64, k * 2 * CV_PI / 3 - CV_PI / 2});
  try {
    PlanSequence(s, "the three frames alone");
  } catch (const InputError& e) {
    std::printf("sherd, the three frames alone: %s\n", e.what());
  }
  Sequence with_gray = OpenCvGrayCode(1280, 800);
  with_gray.frames.insert(with_gray.frames.end(), s.frames.begin(), s.frames.end());
  std::vector<cv::Mat> all = gray_frames;
  all.insert(all.end(), frames.begin(), frames.end());
  const SequencePlan plan = PlanSequence(with_gray, "with Gray");
  DecodedView d;
  const double t = bench::BestSeconds(3, [&] { d = DecodeSequence(with_gray, plan, all, rig.sensor.bits); });
  Row r = Measure(rig, trace, d);
  r.seconds = t;
  Print("sherd, the same with OpenCV's Gray code", all.size(), r);
  std::printf("SinusoidalPattern: OpenCV's best case %.1fx sherd's RMS, coverage %.1f%% against %.1f%%\n\n",
              best_row.rms / r.rms, 100 * best_row.coverage, 100 * r.coverage);
}

void VirtualRig() {
  const VirtualRigModel rig = VirtualRigModel::Default();
  const ObjectScene scene = MakeObjectScene("builtin:amphora");
  const ViewTrace trace = TraceView(scene.scene, rig, rig.camera_from_turntable * RotZ(0.3));
  auto show = [&](const Sequence& s) {
    std::vector<cv::Mat> f;
    for (std::size_t k = 0; k < s.frames.size(); ++k)
      f.push_back(RenderFrame(trace, PreparePattern(RenderPattern(s, k), rig.projector), rig, 5, k));
    return f;
  };
  std::printf("virtual rig: builtin:amphora, 1280x1024 camera, 1280x800 projector, noise 2 grey levels\n");
  std::printf("%-40s %6s %9s %9s %9s\n", "", "frames", "ms/view", "RMS mm", "coverage");
  const PatternSet set = MakePatternSet({});
  const auto def = show(FromPatternSet(set));
  DecodedView d;
  const double t_default = bench::BestSeconds(3, [&] { d = Decode(set, def, rig.sensor.bits); });
  Row r = Measure(rig, trace, d);
  r.seconds = t_default;
  Print("default sequence, device decoder", def.size(), r);
  const std::pair<const char*, Sequence> kinds[] = {
      {"default sequence, general decoder", FromPatternSet(set)},
      {"complementary Gray + 18-step phase", ComplementaryGrayPhase(1280, 800, false, 2, 8, 18)},
      {"phase at 1280, 160, 20, 8 px", MultiFrequencyPhase(1280, 800, false, {{1280, 8}, {160, 8}, {20, 8}, {8, 14}})},
      {"phase at 20.25, 18, 16 px (their beats)", MultiFrequencyPhase(1280, 800, false, {{20.25, 12}, {18, 13}, {16, 13}})},
      {"OpenCV Gray code, general decoder", OpenCvGrayCode(1280, 800)}};
  std::vector<cv::Mat> gray_frames;
  Row ours_gray;
  for (const auto& kind : kinds) {
    const char* name = kind.first;
    const Sequence& s = kind.second;  // named: Clang 14 cannot capture a structured binding
    const auto frames = show(s);
    const SequencePlan plan = PlanSequence(s, name);
    const double t = bench::BestSeconds(3, [&] { d = DecodeSequence(s, plan, frames, rig.sensor.bits); });
    r = Measure(rig, trace, d);
    r.seconds = t;
    Print(name, frames.size(), r);
    gray_frames = frames, ours_gray = r;
  }
  const double t = bench::BestSeconds(1, [&] { d = OpenCvDecode(gray_frames, 1280, 800); });
  r = Measure(rig, trace, d);
  r.seconds = t;
  Print("OpenCV Gray code, OpenCV getProjPixel", gray_frames.size(), r);
  std::printf("OpenCV's Gray code: sherd %.1fx faster, %.1fx lower RMS, coverage %.1f%% against %.1f%%\n",
              r.seconds / ours_gray.seconds, r.rms / ours_gray.rms, 100 * ours_gray.coverage, 100 * r.coverage);
  Sinusoidal(rig, trace, gray_frames);
}

void Statue(const fs::path& data) {
  if (!fs::exists(data / "README.md")) {
    std::printf("real statue: %s not found, skipped\n", data.string().c_str());
    return;
  }
  std::printf("real captures: GSoC 2015 statue, front side, 1920x1280 JPEG, OpenCV Gray code of 1280x800\n");
  std::printf("%-40s %9s %9s %10s\n", "", "ms/view", "decoded", "of image");
  for (int camera : {1, 2}) {
    Sequence s = OpenCvGrayCode(1280, 800);
    for (std::size_t k = 0; k < s.frames.size(); ++k) s.frames[k].file = Cat("pattern_cam", camera, "_im", k + 1, ".jpg");
    const fs::path manifest = fs::temp_directory_path() / Cat("sherd_sequence_bench_", camera, ".json");
    std::ofstream(manifest) << s.ToJson().dump();
    const RawView raw = ReadRawView(data / "statue_front_side", manifest);
    fs::remove(manifest);
    DecodedView ours, theirs;
    const double t_ours = bench::BestSeconds(3, [&] { ours = DecodeSequence(raw.sequence.sequence, raw.sequence.plan, raw.frames, raw.bits); });
    const double t_cv = bench::BestSeconds(1, [&] { theirs = OpenCvDecode(raw.frames, 1280, 800); });
    const double px = double(raw.frames[0].total());
    std::printf("camera %d: %-31s %9.1f %9ld %9.1f%%\n", camera, "sherd", 1000 * t_ours, ours.Valid(), 100 * ours.Valid() / px);
    std::printf("camera %d: %-31s %9.1f %9ld %9.1f%%\n", camera, "OpenCV getProjPixel", 1000 * t_cv, theirs.Valid(),
                100 * theirs.Valid() / px);
  }
}

}  // namespace

// Each effect of [sim.light] alone, then all, on the default sequence and on periods in a
// narrow band (unwrapped by their beats); over the whole object.
void Unkind() {
  std::printf("virtual rig, one effect at a time (RMS mm / coverage / flying points over the lit object):\n");
  std::vector<std::pair<const char*, LightTransport>> effects(6);
  effects[0].first = "kind";
  effects[1].first = "bounce", effects[1].second.interreflection = 1;
  effects[2].first = "subsurface 0.3 mm", effects[2].second.subsurface_mm = 0.3;
  effects[3].first = "specular 0.5, shininess 40", effects[3].second.specular = 0.5;
  effects[4].first = "apertures 2 mm / 4 mm", effects[4].second.camera_aperture_mm = 2;
  effects[4].second.projector_aperture_mm = 4;
  effects[5].first = "all four";
  effects[5].second = effects[4].second;
  effects[5].second.interreflection = 1, effects[5].second.subsurface_mm = 0.3, effects[5].second.specular = 0.5;
  SequenceOptions beats;
  beats.kind = SequenceKind::kMultiFrequency, beats.periods_px = {20.25, 18, 16}, beats.steps = {12, 13, 13};
  const ProjectedSequence sequences[] = {MakeProjectedSequence({}, 1280, 800), MakeProjectedSequence(beats, 1280, 800)};
  std::printf("%-10s %-28s %-26s %-26s\n", "", "", "default", "20.25/18/16 px by beats");
  for (const char* spec : {"builtin:bowl", "builtin:amphora"}) {
    const ObjectScene scene = MakeObjectScene(spec);
    for (const auto& [name, light] : effects) {
      VirtualRigModel rig = VirtualRigModel::Default();
      rig.light = light;
      const ViewTrace trace = TraceView(scene.scene, rig, rig.camera_from_turntable * RotZ(0.3));
      std::printf("%-10s %-28s", spec + 8, name);
      for (const ProjectedSequence& s : sequences) {
        const std::vector<cv::Mat> patterns = s.Render();
        std::vector<cv::Mat> frames;
        for (std::size_t k = 0; k < patterns.size(); ++k)
          frames.push_back(RenderFrame(trace, PreparePattern(patterns[k], rig.projector), rig, 5, k));
        DecodedView d;
        s.Decode(frames, rig.sensor.bits, {}, &d);
        const Row r = Measure(rig, trace, d);
        std::printf(" %.4f / %5.1f%% / %-5ld     ", r.rms, 100 * r.coverage, r.flying);
      }
      std::printf("\n");
    }
  }
  std::printf("\n");
}

int main() {
  sherd::KeepLargeBlocks();  // the heap as the programs keep it
  VirtualRig();
  Unkind();
  Statue(fs::path(SHERD_DATA) / "gsoc2015_statue_graycode");
  return 0;
}
