// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/light_transport.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "common/base/error.h"
#include "common/sim/render.h"
#include "common/sim/render_internal.h"

namespace sherd {

void LightTransport::Check() const {
  for (double v : {interreflection, subsurface_mm, specular, camera_aperture_mm, camera_focus_mm,
                   projector_aperture_mm, projector_focus_mm})
    SHERD_CHECK_INPUT(std::isfinite(v) && v >= 0, "sim light: settings must be finite and >= 0");
  SHERD_CHECK_INPUT(subsurface_share >= 0 && subsurface_share <= 1, "sim light: subsurface_share must be 0..1");
  SHERD_CHECK_INPUT(shininess >= 1 && shininess <= 10000, "sim light: shininess must be 1..10000");
  SHERD_CHECK_INPUT(interreflection <= 1, "sim light: interreflection must be 0..1 (1 is the physics)");
}

double DefocusSigmaPx(double aperture_mm, double f_px, double focus_mm, double z_mm) {
  if (aperture_mm <= 0) return 0;
  const double depth = std::isfinite(z_mm) && z_mm > 0 ? std::abs(z_mm - focus_mm) / z_mm : 1.0;
  return std::min(64.0, aperture_mm * f_px / focus_mm * depth / 4);
}

double CameraFocusMm(const VirtualRigModel& rig) {
  return rig.light.camera_focus_mm > 0 ? rig.light.camera_focus_mm : rig.camera_from_turntable.translation().z();
}

double ProjectorFocusMm(const VirtualRigModel& rig) {
  if (rig.light.projector_focus_mm > 0) return rig.light.projector_focus_mm;
  return (rig.camera_from_projector.inverse() * rig.camera_from_turntable.translation()).z();
}

namespace {

// An image blurred at a ladder of Gaussian sigmas, read at any sigma in between.
struct BlurLadder {
  std::vector<float> sigma;
  std::vector<cv::Mat> level;
  BlurLadder(const cv::Mat& image, float max_sigma) {
    for (float s = 0; ; s = s < 1 ? s + 0.5f : s * 1.41421356f) {
      sigma.push_back(s);
      cv::Mat b;  // a new image: blurring into a header of `image` would blur it in place
      if (s > 0) cv::GaussianBlur(image, b, cv::Size(0, 0), s, s, cv::BORDER_REPLICATE);
      level.push_back(s > 0 ? b : image);
      if (s >= max_sigma) break;
    }
  }
  // The level below s and the weight of the one above.
  std::pair<std::size_t, float> Find(float s) const {
    std::size_t i = 0;
    while (i + 2 < sigma.size() && sigma[i + 1] <= s) ++i;
    if (sigma.size() == 1) return {0, 0.f};
    return {i, std::clamp((s - sigma[i]) / (sigma[i + 1] - sigma[i]), 0.f, 1.f)};
  }
  float At(float u, float v, float s) const {
    const auto [i, t] = Find(s);
    const float a = Bilinear(level[i], u, v);
    return t > 0 ? (1 - t) * a + t * Bilinear(level[i + 1], u, v) : a;
  }
  float AtPixel(int x, int y, float s) const {
    const auto [i, t] = Find(s);
    const float a = level[i].at<float>(y, x);
    return t > 0 ? (1 - t) * a + t * level[i + 1].at<float>(y, x) : a;
  }
};

float MaxOf(const SampleBuffer& v) { return v.empty() ? 0.f : *std::max_element(v.begin(), v.end()); }
float MaxOf(const cv::Mat& m) {
  double hi = 0;
  if (!m.empty()) cv::minMaxLoc(m, nullptr, &hi);
  return float(hi);
}

// Per pixel, from the samples: the diffuse light leaving, the mean albedo and the specular light.
struct PixelLight {
  cv::Mat diffuse, albedo, specular;
};

// Light below the surface leaves it spread over the kernel, with the local albedo. Taken
// in the projector's image at each sample's scale (its px per mm), where every surface's
// light stays its own: the camera's image would mix a handle's light into the body behind.
// Not modelled: the shift a phase takes where the albedo changes within the kernel.
PixelLight GatherSamples(const ViewTrace& tr, const cv::Mat& emitted, const LightTransport& light) {
  const bool scatter = !tr.subsurface_blur.empty(), defocus = !tr.projector_blur.empty();
  const float share = float(light.subsurface_share);
  std::unique_ptr<BlurLadder> ladder;
  if (scatter || defocus)
    ladder = std::make_unique<BlurLadder>(emitted, std::hypot(MaxOf(tr.projector_blur), MaxOf(tr.subsurface_blur)));
  PixelLight p;
  for (cv::Mat* m : {&p.diffuse, &p.albedo, &p.specular}) m->create(tr.height, tr.width, CV_32F);
  const int S = tr.samples;
  tbb::parallel_for(0, tr.height, [&](int y) {
    for (int x = 0; x < tr.width; ++x) {
      float out = 0, a = 0, spec = 0;
      for (int s = 0; s < S; ++s) {
        const std::size_t k = (std::size_t(y) * tr.width + x) * S + s;
        a += tr.albedo[k];
        if (!(tr.lit[k] > 0)) continue;
        const float d = defocus ? tr.projector_blur[k] : 0.f;
        const float sharp = ladder ? ladder->At(tr.u[k], tr.v[k], d) : Bilinear(emitted, tr.u[k], tr.v[k]);
        float e = sharp;
        if (scatter) {
          const float b = tr.subsurface_blur[k];
          e = (1 - share) * sharp + share * ladder->At(tr.u[k], tr.v[k], std::sqrt(d * d + b * b));
        }
        out += tr.albedo[k] * tr.lit[k] * e;
        if (!tr.specular.empty()) spec += tr.specular[k] * sharp;
      }
      p.diffuse.at<float>(y, x) = out / S;
      p.albedo.at<float>(y, x) = a / S, p.specular.at<float>(y, x) = spec / S;
    }
  });
  return p;
}

// The bounce: each receiver's irradiance from the blocks' mean levels, interpolated to every
// pixel and reflected with its albedo.
cv::Mat Indirect(const ViewTrace& tr, const cv::Mat& emitted, const cv::Mat& albedo) {
  const Bounce& b = tr.bounce;
  cv::Mat levels;
  cv::resize(emitted, levels, b.blocks, 0, 0, cv::INTER_AREA);
  const float* level = levels.ptr<float>(0);
  cv::Mat grid(b.rows, b.cols, CV_32F), seen(b.rows, b.cols, CV_32F);
  for (int i = 0; i < b.rows * b.cols; ++i) {
    float e = 0;
    for (const auto& [block, w] : b.weights[std::size_t(i)]) e += w * level[block];
    grid.at<float>(i / b.cols, i % b.cols) = e;
    seen.at<float>(i / b.cols, i % b.cols) = b.surface[std::size_t(i)] ? 1.f : 0.f;
  }
  // Interpolated over the receivers on a surface only, so a silhouette's pixels are not
  // darkened by the background's receivers.
  const cv::Size size(b.cols * b.step, b.rows * b.step);
  cv::Mat full, weight;
  cv::resize(grid, full, size, 0, 0, cv::INTER_LINEAR);
  cv::resize(seen, weight, size, 0, 0, cv::INTER_LINEAR);
  const cv::Rect image(0, 0, tr.width, tr.height);
  cv::Mat out = full(image) / cv::max(weight(image), 1e-3f);
  return out.mul(albedo);
}

}  // namespace

cv::Mat LightIrradiance(const ViewTrace& tr, const cv::Mat& emitted, const VirtualRigModel& rig) {
  PixelLight p = GatherSamples(tr, emitted, rig.light);
  cv::Mat irr = p.diffuse + p.specular + p.albedo * rig.ambient;
  if (!tr.bounce.Empty()) irr += Indirect(tr, emitted, p.albedo);
  irr *= rig.sensor.exposure;
  if (!tr.camera_blur.empty()) {
    const BlurLadder ladder(irr, MaxOf(tr.camera_blur));
    cv::Mat out(irr.size(), CV_32F);
    tbb::parallel_for(0, irr.rows, [&](int y) {
      for (int x = 0; x < irr.cols; ++x) out.at<float>(y, x) = ladder.AtPixel(x, y, tr.camera_blur.at<float>(y, x));
    });
    irr = out;
  }
  if (rig.sensor.defocus_px > 0)
    cv::GaussianBlur(irr, irr, cv::Size(0, 0), rig.sensor.defocus_px, rig.sensor.defocus_px, cv::BORDER_REPLICATE);
  return irr;
}

}  // namespace sherd
