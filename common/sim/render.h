// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Image formation of the virtual rig: what a camera sees when a projector shines a
// pattern onto a scene on the turntable. Per camera sample: the first hit of the camera
// ray; the hit projected into the projector (intrinsics and distortion); a shadow ray to
// the projector's centre; then per pattern frame
//   irradiance = albedo * (ambient + gain * emitted(u, v) * cos(theta))
// with emitted = blur(black + (1 - black) * pattern^gamma), the projector's response and
// defocus; and the camera's exposure, shot and read noise, gamma, saturation and
// quantisation. The geometry is traced once per view (TraceView); each pattern frame is
// then only a resample plus noise (RenderFrame), which makes long sequences cheap.

#include <cstdint>
#include <opencv2/core.hpp>
#include <memory>
#include <utility>
#include <vector>

#include "common/geometry/transform.h"
#include "common/sim/light_transport.h"
#include "common/sim/scene.h"
#include "common/sl/calibration.h"
#include "common/sl/camera.h"

namespace sherd {

struct ProjectorOptics {
  PinholeCamera intrinsics;
  double gain = 1.0;         // irradiance of a full-white pixel on a surface facing it
  double gamma = 1.0;        // emitted = value^gamma; 2.2 for an uncorrected display
  double black_level = 0.0;  // light leaking through a black pixel, fraction of white
  double defocus_px = 0.0;   // Gaussian sigma of the lens blur, projector pixels
  // A real projector's light falls off as 1/d^2 (a pixel's cone spreads over d^2); > 0
  // switches that on, with `gain` holding at this distance. 0: the kind projector, whose
  // light is the same at every distance.
  double falloff_mm = 0.0;
  // gain at distance d from the projector's centre.
  double GainAt(double d_mm) const { return falloff_mm > 0 ? gain * (falloff_mm / d_mm) * (falloff_mm / d_mm) : gain; }
  void Check() const;
};

struct CameraSensor {
  // Scales irradiance (1 maps irradiance 1 to full scale). 1.5 puts the brightest clay
  // of the built-in relics at ~75% of full scale, as an operator exposes for a scan.
  double exposure = 1.5;
  double gamma = 1.0;          // output = linear^(1/gamma)
  double read_noise_dn = 2.0;  // Gaussian sigma, in output grey levels
  double full_well_e = 0.0;    // electrons at full scale, for shot noise; 0 = no shot noise
  int bits = 8;                // 8, 10, 12 or 16
  double defocus_px = 0.0;     // Gaussian sigma of the lens blur, camera pixels
  int supersampling = 1;       // n: n x n stratified rays per pixel (mixed pixels at edges)
  void Check() const;
  double MaxLevel() const { return double((1u << bits) - 1); }
};

// Where the rig's parts stand, for VirtualRigModel::Default.
struct RigLayout {
  double standoff_mm = 400;         // camera centre to the aim point
  double triangulation_deg = 20;    // angle between camera and projector seen from the aim point
  double elevation_deg = 20;        // camera and projector above the platter plane
  double aim_height_mm = 70;        // aim point on the axis above the platter
  void Check() const;
};

struct VirtualRigModel {
  PinholeCamera camera;
  CameraSensor sensor;
  ProjectorOptics projector;
  double ambient = 0.0;  // ambient irradiance, as a fraction of the projector's full white
  LightTransport light;  // interreflection, subsurface scattering, specular, depth of field
  Rigid3d camera_from_projector = Rigid3d::Identity();
  Rigid3d camera_from_turntable = Rigid3d::Identity();
  std::uint64_t seed = 1;

  // The defaults of the design: camera 1280x1024, projector 1280x800, 400 mm stand-off,
  // 20 degree triangulation angle, read noise 2 grey levels on 8 bits.
  static VirtualRigModel Default(const RigLayout& layout = {});
  void Check() const;
  // The rig's true calibration, as a perfect calibration would find it.
  Calibration TrueCalibration() const;
};

// Geometry of one view, traced once; the truth is from each pixel's centre ray.
// Per-sample storage that TraceView writes whole: its floats are not zeroed first. A
// supersampled view holds 10^7 samples a field, and zeroing them in one thread before the
// parallel trace wrote them again was a fifth of a virtual calibration's time.
template <typename T>
struct UninitialisedAllocator : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = UninitialisedAllocator<U>;
  };
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using SampleBuffer = std::vector<float, UninitialisedAllocator<float>>;

struct ViewTrace {
  int width = 0, height = 0, samples = 1;   // samples per pixel
  SampleBuffer u, v;        // projector pixel coordinates per sample
  SampleBuffer albedo;      // 0 where the ray hit nothing
  SampleBuffer lit;         // gain * cos(theta) where the projector lights the sample, else 0
  cv::Mat points;    // CV_64FC3, camera frame, NaN where nothing was hit
  cv::Mat normals;   // CV_32FC3, camera frame, facing the camera
  cv::Mat labels;    // CV_8U, SurfaceLabel
  cv::Mat chroma;    // CV_32FC3 (B, G, R): the surface's colour over its Rec. 709 luminance, 1 where grey
  cv::Mat lit_mask;  // CV_8U, 255 where the projector lights the surface
  cv::Mat proj_uv;   // CV_64FC2, projector coordinates of the true point (NaN if none)
  // With rig.light: per sample, the specular reflectance toward the camera, the projector's
  // blur at the sample's depth and the subsurface kernel there (sigmas, projector px); per
  // pixel, the camera's blur (sigma, camera px); the one-bounce transport.
  SampleBuffer specular, projector_blur, subsurface_blur;
  cv::Mat camera_blur;
  Bounce bounce;
};

ViewTrace TraceView(const Scene& scene, const VirtualRigModel& rig, const Rigid3d& camera_from_object);

// The per-pixel parts of rig.light (the camera's blur, the bounce),
// for a trace whose samples TraceView has made.
void TraceLight(const Scene& scene, const VirtualRigModel& rig, const Rigid3d& camera_from_object, ViewTrace* trace);
// Irradiance with rig.light's effects, exposure applied (CV_32F, 1 = full scale).
cv::Mat LightIrradiance(const ViewTrace& trace, const cv::Mat& emitted, const VirtualRigModel& rig);

// One sample per pixel from many, so that each frame costs one lookup per pixel: the albedo
// averaged, the projector's light weighted by it and looked up at the weighted mean of the
// samples' projector coordinates. Exact under light even across a pixel's footprint (a
// board's print under the room's light or a uniform grey), to first order under a pattern
// (taken as linear across one camera pixel, ~1 projector pixel on the virtual rig).
ViewTrace CollapseSamples(ViewTrace trace);

// A pattern (CV_8U, CV_16U or CV_32F in [0, 1], projector size, one channel) turned into
// the light the projector emits: response curve and lens blur applied. Do this once per
// pattern, not once per view.
cv::Mat PreparePattern(const cv::Mat& pattern, const ProjectorOptics& projector);

// Noise-free irradiance at the sensor after exposure (CV_32F, 1 = full scale).
cv::Mat RenderIrradiance(const ViewTrace& trace, const cv::Mat& emitted, const VirtualRigModel& rig);
// A camera frame: CV_8U for 8 bits, CV_16U otherwise. Noise is a pure function of
// (rig.seed, view_key, frame_key), so a frame can be rendered again identically.
cv::Mat RenderFrame(const ViewTrace& trace, const cv::Mat& emitted, const VirtualRigModel& rig,
                    std::uint64_t view_key, std::uint64_t frame_key);
// Noise, response and quantisation applied to an irradiance image.
cv::Mat ApplySensor(const cv::Mat& irradiance, const CameraSensor& sensor, std::uint64_t key);

}  // namespace sherd
