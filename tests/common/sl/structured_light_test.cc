// SPDX-License-Identifier: GPL-3.0-or-later
// Patterns -> virtual rig -> decode -> triangulate, measured against the rig's truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/base/error.h"
#include "common/sim/mesh_distance.h"
#include "common/sim/object_scene.h"
#include "common/sim/render.h"
#include "common/sl/decode.h"
#include "common/sl/patterns.h"
#include "common/sl/triangulate.h"

namespace sherd {
namespace {

struct Capture {
  VirtualRigModel rig;
  Rigid3d camera_from_object;
  ViewTrace trace;
  std::vector<cv::Mat> frames;
  PatternSet set;
};

Capture Render(const ObjectScene& scene, VirtualRigModel rig, const PatternOptions& po, double angle) {
  Capture c;
  c.rig = rig;
  c.set = MakePatternSet(po);
  c.camera_from_object = rig.camera_from_turntable * RotZ(angle);
  c.trace = TraceView(scene.scene, rig, c.camera_from_object);
  const auto patterns = RenderPatterns(c.set);
  for (std::size_t k = 0; k < patterns.size(); ++k)
    c.frames.push_back(RenderFrame(c.trace, PreparePattern(patterns[k], rig.projector), rig, 7, k));
  return c;
}

struct Figures {
  double rms = 0, max = 0, coverage = 0;
  long points = 0, lit = 0, flying = 0;
};

const ObjectScene& Amphora();

// Per-pixel comparison with the true point on the same camera ray, object pixels only;
// and, for every point, its distance to the true surfaces (the object's mesh, whose
// vertices lie ~0.4 mm apart, and the platter plane): a flying pixel bridging a depth
// gap is millimetres from both.
double DistanceToAmphora(const Eigen::Vector3d& q) {
  static const MeshDistance distance(*Amphora().mesh);
  return distance.Distance(q);
}

Figures Measure(const Capture& c, const PointMap& pm) {
  const Rigid3d object_from_camera = c.camera_from_object.inverse();
  Figures f;
  double sum2 = 0;
  for (int y = 0; y < c.trace.height; ++y)
    for (int x = 0; x < c.trace.width; ++x) {
      const bool object = c.trace.labels.at<std::uint8_t>(y, x) == std::uint8_t(SurfaceLabel::kObject);
      const bool lit = c.trace.lit_mask.at<std::uint8_t>(y, x) != 0;
      if (object && lit) ++f.lit;
      const int i = pm.index.at<int>(y, x);
      if (i < 0) continue;
      const Eigen::Vector3f pe = pm.cloud.positions[std::size_t(i)];
      const cv::Vec3f p(pe.x(), pe.y(), pe.z());
      const Eigen::Vector3d q = object_from_camera * Eigen::Vector3d(p[0], p[1], p[2]);
      if (std::abs(q.z()) > 1.0 && DistanceToAmphora(q) > 1.0) ++f.flying;
      if (!object || !lit) continue;
      const cv::Vec3d t = c.trace.points.at<cv::Vec3d>(y, x);
      const double e = cv::norm(cv::Vec3d(p) - t);
      sum2 += e * e;
      f.max = std::max(f.max, e);
      ++f.points;
    }
  f.rms = std::sqrt(sum2 / std::max(1L, f.points));
  f.coverage = double(f.points) / std::max(1L, f.lit);
  return f;
}

const ObjectScene& Amphora() {
  static const ObjectScene s = MakeObjectScene("builtin:amphora");
  return s;
}

TEST(StructuredLight, PatternSetAndManifest) {
  PatternOptions o;
  const PatternSet s = MakePatternSet(o);
  EXPECT_EQ(s.GrayBits(Axis::kColumn), 10);  // 640 cells of 2 px
  EXPECT_EQ(s.frames.size(), 2u + 20 + 16);
  const PatternSet back = PatternSet::FromManifest(s.Manifest(), "m");
  EXPECT_EQ(back.frames.size(), s.frames.size());
  auto bad = s.Manifest();
  bad["patterns"].erase(3);
  EXPECT_THROW(PatternSet::FromManifest(bad, "m"), InputError);
  o.phase_period_px = 4;  // less than 3 cells of 2 px
  EXPECT_THROW(o.Check(), InputError);
  // Gray code: neighbouring cells differ in exactly one frame.
  const auto p = RenderPatterns(s);
  for (int x = 0; x + 2 < o.width; x += 2) {
    int changes = 0;
    for (std::size_t k = 2; k < 22; k += 2) changes += p[k].at<std::uint8_t>(0, x) != p[k].at<std::uint8_t>(0, x + 2);
    EXPECT_EQ(changes, 1) << x;
  }
}

TEST(StructuredLight, AmphoraDefaultNoise) {
  const Capture c = Render(Amphora(), VirtualRigModel::Default(), PatternOptions{}, 0.3);
  const DecodedView d = Decode(c.set, c.frames, c.rig.sensor.bits);
  const PointMap pm = Triangulator(c.rig.TrueCalibration()).Triangulate(d);
  const Figures f = Measure(c, pm);
  std::printf("default noise: RMS %.4f mm, max %.3f mm, coverage %.2f%% of %ld lit object pixels, %ld flying\n", f.rms,
              f.max, 100 * f.coverage, f.lit, f.flying);
  EXPECT_LE(f.rms, 0.05);
  EXPECT_GE(f.coverage, 0.95);
  EXPECT_LE(f.max, 0.5);
  EXPECT_EQ(f.flying, 0);
  // Normals: unit, towards the camera, and along the true surface's (central differences of
  // the true points, where the four neighbours are on the object).
  std::vector<double> angles;
  long facing_away = 0, not_unit = 0;
  auto truth = [&](int x, int y) { return Eigen::Vector3d(c.trace.points.at<cv::Vec3d>(y, x).val); };
  auto on_object = [&](int x, int y) {
    return c.trace.labels.at<std::uint8_t>(y, x) == std::uint8_t(SurfaceLabel::kObject);
  };
  for (int y = 1; y + 1 < c.trace.height; ++y)
    for (int x = 1; x + 1 < c.trace.width; ++x) {
      const int i = pm.index.at<int>(y, x);
      if (i < 0) continue;
      const Eigen::Vector3d n = pm.cloud.normals[i].cast<double>(), p = pm.cloud.positions[i].cast<double>();
      not_unit += std::abs(n.norm() - 1) > 1e-4;
      facing_away += n.dot(p) > 0;
      if (!on_object(x, y) || !on_object(x - 1, y) || !on_object(x + 1, y) || !on_object(x, y - 1) ||
          !on_object(x, y + 1))
        continue;
      Eigen::Vector3d t = (truth(x, y + 1) - truth(x, y - 1)).cross(truth(x + 1, y) - truth(x - 1, y));
      if (!(t.norm() > 0)) continue;
      t.normalize();
      if (t.dot(p) > 0) t = -t;
      angles.push_back(std::acos(std::clamp(n.dot(t), -1.0, 1.0)) * 180 / std::numbers::pi);
    }
  ASSERT_GT(angles.size(), 100000u);
  std::sort(angles.begin(), angles.end());
  const double median = angles[angles.size() / 2], p95 = angles[angles.size() * 95 / 100];
  std::printf("normals: median %.2f deg, 95th percentile %.2f deg from the true surface's\n", median, p95);
  EXPECT_EQ(not_unit, 0);
  EXPECT_EQ(facing_away, 0);
  EXPECT_LE(median, 3.0);
  EXPECT_LE(p95, 10.0);
}

TEST(StructuredLight, AmphoraGammaAndAmbient) {
  VirtualRigModel rig = VirtualRigModel::Default();
  rig.projector.gamma = 2.2;
  rig.ambient = 0.3;
  const Capture c = Render(Amphora(), rig, PatternOptions{}, 0.3);
  const DecodedView d = Decode(c.set, c.frames, c.rig.sensor.bits);
  const PointMap pm = Triangulator(c.rig.TrueCalibration()).Triangulate(d);
  const Figures f = Measure(c, pm);
  std::printf("gamma 2.2 + 30%% ambient: RMS %.4f mm, max %.3f mm, coverage %.2f%%\n", f.rms, f.max, 100 * f.coverage);
  EXPECT_LE(f.rms, 0.08);
  EXPECT_GE(f.coverage, 0.95);
}

// Each point's colour is the surface's albedo: the decoded white - black undone of the
// projector's shading (incidence, and distance where the projector's light falls off) by the
// calibration's radiometry, with ambient light and a gamma-2.2 projector in the way, and a
// capture exposed longer than the calibration was.
struct ColourFigures {
  double median_error = 0, p10 = 0, p90 = 0;
};

ColourFigures MeasureColours(const Capture& c, const PointMap& pm) {
  std::vector<double> errors;
  for (int y = 1; y + 1 < c.trace.height; ++y)
    for (int x = 1; x + 1 < c.trace.width; ++x) {
      const int i = pm.index.at<int>(y, x);
      if (i < 0 || c.trace.labels.at<std::uint8_t>(y, x) != std::uint8_t(SurfaceLabel::kObject)) continue;
      const double truth = 255 * c.trace.albedo[std::size_t(y) * std::size_t(c.trace.width) + std::size_t(x)];
      errors.push_back(pm.cloud.colors[std::size_t(i)][0] - truth);
    }
  std::sort(errors.begin(), errors.end());
  const std::size_t n = errors.size();
  return {errors[n / 2], errors[n / 10], errors[n * 9 / 10]};
}

TEST(StructuredLight, ColoursAreTheAlbedo) {
  for (const double falloff_mm : {0.0, 400.0}) {
    VirtualRigModel rig = VirtualRigModel::Default();
    rig.projector.gamma = 2.2;
    rig.projector.falloff_mm = falloff_mm;
    rig.ambient = 0.2;
    const Calibration calibration = rig.TrueCalibration();
    rig.sensor.exposure *= 0.8;  // the capture: 0.8 x the calibration's exposure
    const Capture c = Render(Amphora(), rig, PatternOptions{}, 0.3);
    const DecodedView d = Decode(c.set, c.frames, c.rig.sensor.bits);
    TriangulateOptions o;
    o.exposure_ratio = 0.8;
    const ColourFigures f = MeasureColours(c, Triangulator(calibration).Triangulate(d, o));
    std::printf("colours, projector falloff %s: median error %+.2f grey levels, 80 %% within [%+.1f, %+.1f]\n",
                falloff_mm > 0 ? "1/d^2" : "none", f.median_error, f.p10, f.p90);
    // One view's point by point spread is the camera's noise through the shading's (the
    // fused model averages it down); the median is what must be true.
    EXPECT_LE(std::abs(f.median_error), 1.5);
    EXPECT_GE(f.p10, -10);
    EXPECT_LE(f.p90, 10);
  }
}

TEST(StructuredLight, ShadowsAndOutsideGiveNoPoints) {
  const Capture c = Render(Amphora(), VirtualRigModel::Default(), PatternOptions{}, 0.3);
  const DecodedView d = Decode(c.set, c.frames, c.rig.sensor.bits);
  const PointMap pm = Triangulator(c.rig.TrueCalibration()).Triangulate(d);
  long unlit = 0, unlit_points = 0;
  for (int y = 0; y < c.trace.height; ++y)
    for (int x = 0; x < c.trace.width; ++x)
      if (!c.trace.lit_mask.at<std::uint8_t>(y, x)) {
        ++unlit;
        unlit_points += pm.index.at<int>(y, x) >= 0;
      }
  EXPECT_GT(unlit, 100000);
  EXPECT_EQ(unlit_points, 0);
}

TEST(StructuredLight, NoFlyingPixelsAtDepthEdgesWithMixedPixels) {
  // Supersampling makes silhouette pixels mix the handle and the body behind it, as real
  // pixels do; their decoded depth lies between the two surfaces.
  VirtualRigModel rig = VirtualRigModel::Default();
  rig.sensor.supersampling = 3;
  const Capture c = Render(Amphora(), rig, PatternOptions{}, 0.3);
  const DecodedView d = Decode(c.set, c.frames, c.rig.sensor.bits);
  const PointMap pm = Triangulator(c.rig.TrueCalibration()).Triangulate(d);
  const Figures f = Measure(c, pm);
  std::printf("mixed pixels: %ld flying of %zu points, coverage %.2f%%\n", f.flying, pm.cloud.size(), 100 * f.coverage);
  EXPECT_EQ(f.flying, 0);
  EXPECT_GE(f.coverage, 0.9);
  // The decoder already rejects most mixed pixels (their Gray code and phase disagree).
  // Make the worst case: every pixel between two decoded pixels across a depth gap gets
  // the mean of their columns, a mixed pixel that slipped through.
  DecodedView mixed = d;
  long injected = 0;
  for (int y = 0; y < d.height; ++y)
    for (int x = 1; x + 1 < d.width; ++x) {
      const float l = d.u.at<float>(y, x - 1), r = d.u.at<float>(y, x + 1);
      const double zl = c.trace.points.at<cv::Vec3d>(y, x - 1)[2], zr = c.trace.points.at<cv::Vec3d>(y, x + 1)[2];
      if (std::isnan(l) || std::isnan(r) || !(std::abs(zl - zr) > 5)) continue;
      mixed.u.at<float>(y, x) = 0.5f * (l + r);
      mixed.flags.at<std::uint8_t>(y, x) = 0;
      ++injected;
    }
  const Triangulator tri(c.rig.TrueCalibration());
  TriangulateOptions off;
  off.jump_floor_mm = 1e6;
  const Figures unfiltered = Measure(c, tri.Triangulate(mixed, off)), filtered = Measure(c, tri.Triangulate(mixed));
  std::printf("%ld injected mixed pixels: %ld fly without the discontinuity cut, %ld with it\n", injected,
              unfiltered.flying, filtered.flying);
  EXPECT_GT(injected, 100);
  EXPECT_GT(unfiltered.flying, 100);
  EXPECT_EQ(filtered.flying, 0);
}

TEST(StructuredLight, ProjectorDistortionIsTriangulatedExactly) {
  VirtualRigModel rig = VirtualRigModel::Default();
  rig.projector.intrinsics.distortion = {-0.08, 0.03, 0.0005, -0.0004, 0.0};
  rig.camera.distortion = {0.05, -0.02, 0.0003, 0.0002, 0.0};
  rig.sensor.read_noise_dn = 0.5;
  const Capture c = Render(Amphora(), rig, PatternOptions{}, 0.3);
  const DecodedView d = Decode(c.set, c.frames, c.rig.sensor.bits);
  const PointMap pm = Triangulator(c.rig.TrueCalibration()).Triangulate(d);
  const Figures f = Measure(c, pm);
  std::printf("distorted lenses: RMS %.4f mm, coverage %.2f%%\n", f.rms, 100 * f.coverage);
  EXPECT_LE(f.rms, 0.03);
  EXPECT_GE(f.coverage, 0.95);
}

TEST(StructuredLight, RowsCheckEpipolarGeometry) {
  PatternOptions o;
  o.rows = true;
  const Capture c = Render(Amphora(), VirtualRigModel::Default(), o, 0.3);
  const DecodedView d = Decode(c.set, c.frames, c.rig.sensor.bits);
  EXPECT_GT(cv::countNonZero(d.v == d.v), 100000);
  const PointMap pm = Triangulator(c.rig.TrueCalibration()).Triangulate(d);
  const Figures f = Measure(c, pm);
  EXPECT_LE(f.rms, 0.05);
  EXPECT_GE(f.coverage, 0.95);
  // A wrong calibration breaks the epipolar check: most points are rejected.
  Calibration wrong = c.rig.TrueCalibration();
  wrong.cameras[0].camera_from_projector.translation().y() += 5;
  EXPECT_LT(Triangulator(wrong).Triangulate(d).cloud.size(), pm.cloud.size() / 4);
}

// A camera that sees the projector's own image, pixel for pixel: every pixel decodes to
// its own column and row. Told the projector is narrower than it is (same code bits), the
// columns beyond that width are flagged outside and get no coordinate.
TEST(StructuredLight, TheProjectorsOwnImageDecodesToItsPixels) {
  const PatternSet shown = MakePatternSet({});
  std::vector<cv::Mat> frames;
  for (const cv::Mat& p : RenderPatterns(shown)) {
    cv::Mat f;
    p.convertTo(f, CV_8U, 0.8, 20);  // below saturation, above the black floor
    frames.push_back(f);
  }
  PatternOptions narrow;
  narrow.width = 1100;
  const PatternSet told = MakePatternSet(narrow);
  ASSERT_EQ(told.frames.size(), shown.frames.size());
  const DecodedView d = Decode(told, frames, 8);
  long decoded = 0, inside = 0, outside = 0, outside_flagged = 0;
  double worst = 0;
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x) {
      const std::uint8_t flags = d.flags.at<std::uint8_t>(y, x);
      if (x < 1090) {
        ++inside;
        if (flags) continue;
        ++decoded;
        worst = std::max({worst, std::abs(double(d.u.at<float>(y, x)) - x), std::abs(double(d.v.at<float>(y, x)) - y)});
      } else if (x >= 1110) {
        ++outside;
        outside_flagged += (flags & kDecodeOutside) && std::isnan(d.u.at<float>(y, x));
      }
    }
  EXPECT_GT(decoded, 0.99 * double(inside));
  EXPECT_LT(worst, 0.1);
  EXPECT_EQ(outside_flagged, outside);
}

TEST(StructuredLight, DecodeRejectsBadFrames) {
  const PatternSet s = MakePatternSet({});
  std::vector<cv::Mat> frames(s.frames.size(), cv::Mat(64, 64, CV_8U, cv::Scalar(0)));
  EXPECT_THROW(Decode(s, std::vector<cv::Mat>(frames.begin(), frames.end() - 1), 8), InputError);
  frames[5] = cv::Mat(32, 64, CV_8U);
  EXPECT_THROW(Decode(s, frames, 8), InputError);
  frames[5] = cv::Mat(64, 64, CV_32F);
  EXPECT_THROW(Decode(s, frames, 8), InputError);
  frames[5] = cv::Mat(64, 64, CV_8U, cv::Scalar(0));
  const DecodedView d = Decode(s, frames, 8);
  EXPECT_EQ(d.Valid(), 0);  // all black: all shadow
  EXPECT_EQ(cv::countNonZero(d.flags == kDecodeShadow), 64 * 64);
}

}  // namespace
}  // namespace sherd
