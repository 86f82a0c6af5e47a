// SPDX-License-Identifier: GPL-3.0-or-later
// Every kind of sequence the general decoder takes, shown by the virtual rig on a plane and
// on the amphora, measured against the truth beside the device's own sequence and decoder.
// One trace per scene serves every sequence (the program is one test).
#include "common/sl/sequence_decode.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/sim/object_scene.h"
#include "common/sim/render.h"
#include "common/sl/decode.h"
#include "common/sl/triangulate.h"

namespace sherd {
namespace {

struct View {
  VirtualRigModel rig = VirtualRigModel::Default();
  ViewTrace trace;
};

const View& Traced(const std::string& spec, double angle) {
  static std::map<std::string, View> views;
  auto [it, fresh] = views.try_emplace(spec);
  if (fresh) {
    const ObjectScene scene = MakeObjectScene(spec);
    it->second.trace = TraceView(scene.scene, it->second.rig, it->second.rig.camera_from_turntable * RotZ(angle));
  }
  return it->second;
}

std::vector<cv::Mat> Show(const View& v, const Sequence& s) {
  std::vector<cv::Mat> frames;
  for (std::size_t k = 0; k < s.frames.size(); ++k)
    frames.push_back(RenderFrame(v.trace, PreparePattern(RenderPattern(s, k), v.rig.projector), v.rig, 11, k));
  return frames;
}

struct Figures {
  double rms_mm = 0, rms_u = 0, coverage = 0;
  long flying = 0;
  double noise = 0;
  double colour_error = 0;  // median, grey levels, against the true albedo
};

// Object pixels the projector lights; a point over 1 mm off its ray's true point is flying.
Figures Measure(const View& v, const DecodedView& d) {
  const PointMap pm = Triangulator(v.rig.TrueCalibration()).Triangulate(d);
  Figures f;
  double sum_mm = 0, sum_u = 0;
  long lit = 0, n = 0;
  std::vector<double> colour;
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x) {
      if (v.trace.labels.at<std::uint8_t>(y, x) != std::uint8_t(SurfaceLabel::kObject)) continue;
      if (!v.trace.lit_mask.at<std::uint8_t>(y, x)) continue;
      ++lit;
      const int i = pm.index.at<int>(y, x);
      if (i < 0) continue;
      const Eigen::Vector3d p = pm.cloud.positions[std::size_t(i)].cast<double>();
      const double e = (p - Eigen::Vector3d(v.trace.points.at<cv::Vec3d>(y, x).val)).norm();
      if (e > 1.0) {
        ++f.flying;
        continue;
      }
      const double eu = d.u.at<float>(y, x) - v.trace.proj_uv.at<cv::Vec2d>(y, x)[0];
      sum_mm += e * e, sum_u += eu * eu, ++n;
      const double albedo = v.trace.albedo[std::size_t(y) * std::size_t(d.width) + std::size_t(x)];
      colour.push_back(pm.cloud.colors[std::size_t(i)][0] - 255 * albedo);
    }
  if (!colour.empty()) {
    std::nth_element(colour.begin(), colour.begin() + std::ptrdiff_t(colour.size() / 2), colour.end());
    f.colour_error = colour[colour.size() / 2];
  }
  f.rms_mm = std::sqrt(sum_mm / std::max(n, 1L));
  f.rms_u = std::sqrt(sum_u / std::max(n, 1L));
  f.coverage = double(n) / std::max(lit, 1L);
  f.noise = d.noise;
  return f;
}

void Print(const char* scene, const char* kind, std::size_t frames, const Figures& f) {
  std::printf("%-8s %-34s %3zu frames  RMS %.4f mm  %.4f px  coverage %5.1f%%  flying %ld  noise %.2f  colour %+.2f\n",
              scene, kind, frames, f.rms_mm, f.rms_u, 100 * f.coverage, f.flying, f.noise, f.colour_error);
}

Figures Default(const View& v, const char* scene) {
  const PatternSet set = MakePatternSet({});
  const std::vector<cv::Mat> frames = Show(v, FromPatternSet(set));
  const Figures f = Measure(v, Decode(set, frames, v.rig.sensor.bits));
  Print(scene, "default, device decoder", frames.size(), f);
  return f;
}

Figures General(const View& v, const char* scene, const char* kind, const Sequence& s,
                const SequenceDecodeOptions& o = {}) {
  const std::vector<cv::Mat> frames = Show(v, s);
  const Figures f = Measure(v, DecodeSequence(s, PlanSequence(s, kind), frames, v.rig.sensor.bits, o));
  Print(scene, kind, frames.size(), f);
  return f;
}

// Each kind at the default's 38 frames, so the camera's noise weighs alike.
void EveryKindOn(const char* scene, const View& v) {
  const Figures ref = Default(v, scene);
  const Figures same = General(v, scene, "default, general decoder", FromPatternSet(MakePatternSet({})));
  EXPECT_LE(same.rms_mm, 1.1 * ref.rms_mm);
  EXPECT_GE(same.coverage, ref.coverage - 0.02);
  const Figures comp = General(v, scene, "complementary Gray + 18-step phase", ComplementaryGrayPhase(1280, 800, false, 2, 8, 18));
  const Figures multi = General(v, scene, "phase at 1280, 160, 20, 8 px",
                                MultiFrequencyPhase(1280, 800, false, {{1280, 8}, {160, 8}, {20, 8}, {8, 14}}));
  const Figures beats = General(v, scene, "phase at 20.25, 18, 16 px (their beats)",
                                MultiFrequencyPhase(1280, 800, false, {{20.25, 12}, {18, 13}, {16, 13}}));
  for (const Figures* f : {&same, &comp, &multi, &beats}) {
    EXPECT_LE(f->rms_mm, 1.5 * ref.rms_mm);
    // The beats' coarsest level amplifies noise 80x: the darkest pixels cannot be unwrapped.
    EXPECT_GE(f->coverage, (f == &beats ? 0.9 : 0.95) * ref.coverage);
    EXPECT_EQ(f->flying, 0);
    // Colour from white - black, or with no white and black frames from the coarsest
    // sinusoid's amplitude: the albedo either way.
    EXPECT_LE(std::abs(f->colour_error), 2) << scene;
  }
}

TEST(SequenceDecode, EveryKindOnAPlaneAndTheAmphora) {
  EveryKindOn("plane", Traced("builtin:plane", 0));
  EveryKindOn("amphora", Traced("builtin:amphora", 0.3));
}

// OpenCV's Gray code alone, 1-px cells: whole cells would leave 1/sqrt(12) = 0.29 px.
TEST(SequenceDecode, GrayCodeAloneDecodesBelowWholePixels) {
  const View& v = Traced("builtin:plane", 0);
  const Sequence s = OpenCvGrayCode(1280, 800);
  SequenceDecodeOptions cells;
  cells.subpixel_edges = false;
  const Figures whole = General(v, "plane", "OpenCV Gray code, whole cells", s, cells);
  const Figures edges = General(v, "plane", "OpenCV Gray code, stripe edges", s);
  EXPECT_NEAR(whole.rms_u, 1 / std::sqrt(12.0), 0.05);
  EXPECT_LE(edges.rms_u, 0.4 * whole.rms_u);
  EXPECT_LE(edges.rms_mm, 0.5 * whole.rms_mm);
  EXPECT_GE(edges.coverage, 0.95);
  EXPECT_EQ(edges.flying, 0);
}

}  // namespace
}  // namespace sherd
