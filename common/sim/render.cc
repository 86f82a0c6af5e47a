// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/render.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/base/error.h"
#include "common/sim/render_internal.h"

namespace sherd {

void ProjectorOptics::Check() const {
  intrinsics.Check();
  SHERD_CHECK_INPUT(gain >= 0 && std::isfinite(gain), "projector gain must be >= 0");
  SHERD_CHECK_INPUT(gamma > 0 && gamma < 10, "projector gamma must be in (0, 10)");
  SHERD_CHECK_INPUT(black_level >= 0 && black_level < 1, "projector black level must be in [0, 1)");
  SHERD_CHECK_INPUT(defocus_px >= 0 && defocus_px < 50, "projector defocus must be in [0, 50) px");
  SHERD_CHECK_INPUT(falloff_mm >= 0 && std::isfinite(falloff_mm), "projector falloff_mm must be >= 0");
}

void CameraSensor::Check() const {
  SHERD_CHECK_INPUT(exposure > 0 && std::isfinite(exposure), "camera exposure must be positive");
  SHERD_CHECK_INPUT(gamma > 0 && gamma < 10, "camera gamma must be in (0, 10)");
  SHERD_CHECK_INPUT(read_noise_dn >= 0 && std::isfinite(read_noise_dn), "read noise must be >= 0");
  SHERD_CHECK_INPUT(full_well_e >= 0 && std::isfinite(full_well_e), "full well must be >= 0");
  SHERD_CHECK_INPUT(bits == 8 || bits == 10 || bits == 12 || bits == 16, "camera bits must be 8, 10, 12 or 16");
  SHERD_CHECK_INPUT(defocus_px >= 0 && defocus_px < 50, "camera defocus must be in [0, 50) px");
  SHERD_CHECK_INPUT(supersampling >= 1 && supersampling <= 8, "supersampling must be 1..8");
}

void RigLayout::Check() const {
  SHERD_CHECK_INPUT(standoff_mm > 50, "stand-off must be > 50 mm");
  SHERD_CHECK_INPUT(triangulation_deg > 1 && triangulation_deg < 90, "triangulation angle must be in (1, 90) degrees");
  SHERD_CHECK_INPUT(elevation_deg > -80 && elevation_deg < 80, "elevation must be in (-80, 80) degrees");
}

VirtualRigModel VirtualRigModel::Default(const RigLayout& layout) {
  layout.Check();
  VirtualRigModel rig;
  rig.camera.width = 1280;
  rig.camera.height = 1024;
  rig.camera.fx = rig.camera.fy = 1800;  // 284 x 228 mm field at 400 mm
  rig.camera.cx = 639.5;
  rig.camera.cy = 511.5;
  rig.projector.intrinsics.width = 1280;
  rig.projector.intrinsics.height = 800;
  rig.projector.intrinsics.fx = rig.projector.intrinsics.fy = 1600;  // 320 x 200 mm at 400 mm
  rig.projector.intrinsics.cx = 639.5;
  rig.projector.intrinsics.cy = 399.5;
  const double deg = std::numbers::pi / 180;
  const Eigen::Vector3d aim(0, 0, layout.aim_height_mm), up = Eigen::Vector3d::UnitZ();
  auto eye_at = [&](double azimuth) -> Eigen::Vector3d {
    const double el = layout.elevation_deg * deg;
    return aim + layout.standoff_mm * Eigen::Vector3d(std::cos(el) * std::cos(azimuth),
                                                      std::cos(el) * std::sin(azimuth), std::sin(el));
  };
  // Camera on the -y side; the projector beside it, turned by the triangulation angle
  // about the vertical through the aim point, so the baseline is horizontal and the
  // projector's columns carry depth.
  // Azimuth step that makes the angle between the two viewing directions the
  // triangulation angle g at elevation e: cos g = cos^2 e cos d + sin^2 e.
  const double ce = std::cos(layout.elevation_deg * deg), se = std::sin(layout.elevation_deg * deg);
  const double cos_d = (std::cos(layout.triangulation_deg * deg) - se * se) / (ce * ce);
  SHERD_CHECK_INPUT(cos_d > -1 && cos_d < 1, "triangulation angle too large for the elevation");
  const Rigid3d turntable_from_camera = LookAt(eye_at(-std::numbers::pi / 2), aim, up);
  const Rigid3d turntable_from_projector = LookAt(eye_at(-std::numbers::pi / 2 + std::acos(cos_d)), aim, up);
  rig.camera_from_turntable = turntable_from_camera.inverse();
  rig.camera_from_projector = rig.camera_from_turntable * turntable_from_projector;
  return rig;
}

void VirtualRigModel::Check() const {
  camera.Check();
  sensor.Check();
  projector.Check();
  SHERD_CHECK_INPUT(ambient >= 0 && std::isfinite(ambient), "ambient light must be >= 0");
  light.Check();
}

Calibration VirtualRigModel::TrueCalibration() const {
  Calibration c;
  CameraCalibration cam;
  cam.name = "sim0";
  cam.intrinsics = camera;
  cam.camera_from_projector = camera_from_projector;
  cam.camera_from_turntable = camera_from_turntable;
  // White - black of a white surface facing the projector, in 8-bit levels; the sensor's
  // gamma is taken as 1 (a structured-light camera runs linear).
  cam.radiometry.white_level = 255 * sensor.exposure * projector.gain * (1 - projector.black_level);
  cam.radiometry.falloff = projector.falloff_mm > 0 ? 2 : 0;
  if (projector.falloff_mm > 0) cam.radiometry.reference_mm = projector.falloff_mm;
  c.cameras.push_back(cam);
  c.projector = projector.intrinsics;
  return c;
}

namespace {

struct Sample {
  bool hit = false, lit = false;
  double u = 0, v = 0, albedo = 0, lit_weight = 0, specular = 0, projector_blur = 0, subsurface_blur = 0;
  Hit h;
};

// Every field of sample k, zero where the projector does not light it.
void WriteSample(ViewTrace& tr, std::size_t k, const Sample& s) {
  tr.albedo[k] = float(s.albedo);
  tr.u[k] = s.lit ? float(s.u) : 0.f;
  tr.v[k] = s.lit ? float(s.v) : 0.f;
  tr.lit[k] = s.lit ? float(s.lit_weight) : 0.f;
  if (!tr.specular.empty()) tr.specular[k] = s.lit ? float(s.specular) : 0.f;
  if (!tr.projector_blur.empty()) tr.projector_blur[k] = s.lit ? float(s.projector_blur) : 0.f;
  if (!tr.subsurface_blur.empty()) tr.subsurface_blur[k] = s.lit ? float(s.subsurface_blur) : 0.f;
}

}  // namespace

ViewTrace TraceView(const Scene& scene, const VirtualRigModel& rig, const Rigid3d& camera_from_object) {
  rig.Check();
  const int W = rig.camera.width, H = rig.camera.height, n = rig.sensor.supersampling, S = n * n;
  ViewTrace tr;
  tr.width = W;
  tr.height = H;
  tr.samples = S;
  const std::size_t count = std::size_t(W) * H * S;
  // Every sample is written below (zero where nothing lit it), so the buffers start as
  // they are: their pages are first touched by the threads that trace them.
  tr.u.resize(count);
  tr.v.resize(count);
  tr.albedo.resize(count);
  tr.lit.resize(count);
  if (rig.light.specular > 0) tr.specular.resize(count);
  if (rig.light.projector_aperture_mm > 0) tr.projector_blur.resize(count);
  if (rig.light.subsurface_mm > 0) tr.subsurface_blur.resize(count);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  tr.points = cv::Mat(H, W, CV_64FC3, cv::Scalar::all(nan));
  tr.normals = cv::Mat(H, W, CV_32FC3, cv::Scalar::all(0));
  tr.labels = cv::Mat(H, W, CV_8U, cv::Scalar(0));
  tr.chroma = cv::Mat(H, W, CV_32FC3, cv::Scalar::all(1));
  tr.lit_mask = cv::Mat(H, W, CV_8U, cv::Scalar(0));
  tr.proj_uv = cv::Mat(H, W, CV_64FC2, cv::Scalar::all(nan));

  const Rigid3d object_from_camera = camera_from_object.inverse();
  const Rigid3d projector_from_camera = rig.camera_from_projector.inverse();
  const Eigen::Vector3d projector_center = object_from_camera * rig.camera_from_projector.translation();
  const PinholeCamera& proj = rig.projector.intrinsics;

  const LightTransport& light = rig.light;
  const double projector_focus = ProjectorFocusMm(rig);
  // One camera ray through the undistorted point `xy`, with its projector lookup and shadow test.
  const PinholeCamera& cam = rig.camera;
  auto trace = [&](const Eigen::Vector2d& xy) {
    Sample s;
    const Eigen::Vector3d dir_camera = Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
    Ray ray{object_from_camera.translation(), object_from_camera.linear() * dir_camera, 0.0, 1e30};
    if (!scene.Intersect(ray, &s.h)) return s;
    s.hit = true;
    s.albedo = s.h.albedo;
    if (s.h.normal.dot(ray.direction) > 0) s.h.normal = -s.h.normal;  // the side the camera sees
    const Eigen::Vector3d p_proj = projector_from_camera * (camera_from_object * s.h.point);
    Eigen::Vector2d uv;
    if (!proj.Project(p_proj, &uv) || !proj.InImage(uv)) return s;
    const Eigen::Vector3d to_proj = projector_center - s.h.point;
    const double dist = to_proj.norm();
    const Eigen::Vector3d l = to_proj / dist;
    const double cos_theta = s.h.normal.dot(l);
    if (cos_theta <= 0) return s;
    // Offset along the normal so the shadow ray does not hit its own triangle.
    const double eps = 1e-3;
    Ray shadow{s.h.point + eps * s.h.normal, l, eps, dist - 2 * eps};
    if (scene.Occluded(shadow)) return s;
    s.lit = true;
    s.u = uv.x();
    s.v = uv.y();
    const double gain = rig.projector.GainAt(dist);
    s.lit_weight = gain * cos_theta;
    if (light.specular > 0) {
      const Eigen::Vector3d half = (l - ray.direction).normalized();
      s.specular = light.specular * gain * std::pow(std::max(0.0, s.h.normal.dot(half)), light.shininess);
    }
    if (light.projector_aperture_mm > 0)
      s.projector_blur = DefocusSigmaPx(light.projector_aperture_mm, proj.fx, projector_focus, p_proj.z());
    if (light.subsurface_mm > 0) s.subsurface_blur = light.subsurface_mm * proj.fx / p_proj.z();
    return s;
  };

  // A pixel's centre is undistorted by Newton, from the previous pixel's answer; its samples,
  // a fraction of a pixel away, through the distortion's Jacobian there (the map's curvature
  // over a third of a pixel moves them by ~1e-6 px).
  tbb::parallel_for(0, H, [&](int y) {
    Eigen::Vector2d near(nan, nan);
    for (int x = 0; x < W; ++x) {
      const std::size_t base = (std::size_t(y) * W + x) * S;
      const Eigen::Vector2d distorted((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy);
      Eigen::Vector2d centre;
      if (!(near.allFinite() ? cam.UndistortFrom(distorted, near, &centre) : cam.Undistort(distorted, &centre))) {
        near.setConstant(nan);
        for (int k = 0; k < S; ++k) WriteSample(tr, base + std::size_t(k), Sample{});
        continue;
      }
      near = centre;
      const Eigen::Matrix2d to_xy = n == 1 ? Eigen::Matrix2d(Eigen::Matrix2d::Identity())
                                           : Eigen::Matrix2d(cam.DistortJacobian(centre).inverse());
      Sample only;
      for (int sy = 0; sy < n; ++sy)
        for (int sx = 0; sx < n; ++sx) {
          const Eigen::Vector2d offset(((sx + 0.5) / n - 0.5) / cam.fx, ((sy + 0.5) / n - 0.5) / cam.fy);
          const Sample s = trace(n == 1 ? centre : Eigen::Vector2d(centre + to_xy * offset));
          WriteSample(tr, base + std::size_t(sy) * n + sx, s);
          if (n == 1) only = s;
        }
      // Truth: the pixel centre's ray, which one ray per pixel has just traced.
      const Sample c = n == 1 ? only : trace(centre);
      if (!c.hit) continue;
      const Eigen::Vector3d p = camera_from_object * c.h.point;
      const Eigen::Vector3d nrm = camera_from_object.linear() * c.h.normal;
      tr.points.at<cv::Vec3d>(y, x) = cv::Vec3d(p.x(), p.y(), p.z());
      tr.normals.at<cv::Vec3f>(y, x) = cv::Vec3f(float(nrm.x()), float(nrm.y()), float(nrm.z()));
      tr.labels.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(c.h.label);
      const Eigen::Vector3f& rgb = c.h.rgb;
      const float lum = 0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z();
      if (rgb.x() >= 0 && lum > 1e-4f) tr.chroma.at<cv::Vec3f>(y, x) = cv::Vec3f(rgb.z(), rgb.y(), rgb.x()) / lum;
      if (c.lit) {
        tr.lit_mask.at<std::uint8_t>(y, x) = 255;
        tr.proj_uv.at<cv::Vec2d>(y, x) = cv::Vec2d(c.u, c.v);
      }
    }
  });
  if (rig.light.Any()) TraceLight(scene, rig, camera_from_object, &tr);
  return tr;
}

ViewTrace CollapseSamples(ViewTrace tr) {
  const int S = tr.samples;
  if (S == 1) return tr;
  const std::size_t pixels = std::size_t(tr.width) * std::size_t(tr.height);
  SampleBuffer u(pixels), v(pixels), albedo(pixels), lit(pixels);
  tbb::parallel_for(std::size_t(0), pixels, [&](std::size_t i) {
    double a = 0, al = 0, alu = 0, alv = 0;
    for (int s = 0; s < S; ++s) {
      const std::size_t k = i * std::size_t(S) + std::size_t(s);
      const double w = double(tr.albedo[k]) * tr.lit[k];
      a += tr.albedo[k];
      al += w;
      alu += w * tr.u[k];
      alv += w * tr.v[k];
    }
    albedo[i] = float(a / S);
    const bool any = al > 0;
    lit[i] = any ? float(al / a) : 0.f;  // albedo * lit, averaged, is al / S
    u[i] = any ? float(alu / al) : 0.f;
    v[i] = any ? float(alv / al) : 0.f;
  });
  tr.u = std::move(u);
  tr.v = std::move(v);
  tr.albedo = std::move(albedo);
  tr.lit = std::move(lit);
  tr.samples = 1;
  return tr;
}

cv::Mat PreparePattern(const cv::Mat& pattern, const ProjectorOptics& p) {
  const int W = p.intrinsics.width, H = p.intrinsics.height;
  SHERD_CHECK_INPUT(pattern.channels() == 1, "pattern must have one channel, not ", pattern.channels());
  SHERD_CHECK_INPUT(pattern.cols == W && pattern.rows == H, "pattern is ", pattern.cols, "x", pattern.rows,
                    " but the projector is ", W, "x", H);
  cv::Mat v;
  switch (pattern.depth()) {
    case CV_8U: pattern.convertTo(v, CV_32F, 1.0 / 255); break;
    case CV_16U: pattern.convertTo(v, CV_32F, 1.0 / 65535); break;
    case CV_32F: v = pattern.clone(); break;
    default: throw InputError("pattern must be 8-bit, 16-bit or float");
  }
  const float black = float(p.black_level), gamma = float(p.gamma);
  v.forEach<float>([&](float& x, const int*) {
    x = black + (1 - black) * std::pow(std::clamp(x, 0.f, 1.f), gamma);
  });
  if (p.defocus_px > 0) cv::GaussianBlur(v, v, cv::Size(0, 0), p.defocus_px, p.defocus_px, cv::BORDER_REPLICATE);
  return v;
}

namespace {

// Counter-based random numbers, so a frame's noise does not depend on thread scheduling.
inline std::uint64_t SplitMix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// N(0, 1) at the 2^16 quantiles (i + 1/2) / 2^16, by Newton's method on the normal CDF. A
// draw is one look-up: within 4e-5 sigma of an exact draw near the centre, and the 1.5e-5
// of draws beyond 4.3 sigma are clipped there, which a sensor's read noise never shows.
// OpenCV's ziggurat, called per pixel, took a third of a virtual scan's time.
const std::vector<float>& NormalQuantiles() {
  static const std::vector<float> table = [] {
    constexpr int kN = 1 << 16;
    std::vector<float> t(kN);
    double x = 0;
    for (int i = kN / 2; i < kN; ++i) {  // the upper half; the lower is its mirror
      const double p = (i + 0.5) / kN;
      for (int it = 0; it < 100; ++it) {
        const double step = (0.5 * std::erfc(-x / std::numbers::sqrt2) - p) /
                            (std::exp(-0.5 * x * x) / std::sqrt(2 * std::numbers::pi));
        x -= step;
        if (std::abs(step) < 1e-13) break;
      }
      t[i] = float(x);
      t[kN - 1 - i] = float(-x);
    }
    return t;
  }();
  return table;
}

// Normal draws for one row, four from each 64-bit counter-based number.
void RowNormals(std::uint64_t seed, float* out, int n) {
  const float* table = NormalQuantiles().data();
  for (int x = 0; x < n; x += 4) {
    const std::uint64_t bits = SplitMix(seed);
    for (int k = 0; k < 4 && x + k < n; ++k) out[x + k] = table[(bits >> (16 * k)) & 0xFFFF];
  }
}

template <typename T>
void SensorRow(const float* in, T* out, int n, const CameraSensor& sensor, std::uint64_t seed) {
  const bool shot = sensor.full_well_e > 0, read = sensor.read_noise_dn > 0;
  thread_local std::vector<float> normals;
  normals.resize(std::size_t(n) * (shot + read));
  RowNormals(seed, normals.data(), int(normals.size()));
  const float* g_shot = normals.data();
  const float* g_read = normals.data() + (shot ? n : 0);
  const float max_level = float(sensor.MaxLevel()), inv_gamma = float(1.0 / sensor.gamma);
  const float well = float(sensor.full_well_e), sigma = float(sensor.read_noise_dn / sensor.MaxLevel());
  for (int x = 0; x < n; ++x) {
    float s = std::max(0.f, in[x]);
    if (shot) s += std::sqrt(std::min(s, 4.f) * well) / well * g_shot[x];  // Poisson, Gaussian limit
    if (read) s += sigma * g_read[x];
    float level = std::clamp(s, 0.f, 1.f);
    if (inv_gamma != 1.f) level = std::pow(level, inv_gamma);
    out[x] = static_cast<T>(static_cast<unsigned>(level * max_level + 0.5f));  // level >= 0: rounds as std::round
  }
}

void IrradianceRow(const ViewTrace& tr, const cv::Mat& emitted, const VirtualRigModel& rig, int y, float* row) {
  const int S = tr.samples;
  const float ambient = float(rig.ambient), exposure = float(rig.sensor.exposure), inv_s = 1.f / S;
  for (int x = 0; x < tr.width; ++x) {
    const std::size_t base = (std::size_t(y) * tr.width + x) * S;
    float sum = 0;
    for (int s = 0; s < S; ++s) {
      const std::size_t k = base + s;
      float e = ambient;
      if (tr.lit[k] > 0) e += tr.lit[k] * Bilinear(emitted, tr.u[k], tr.v[k]);
      sum += tr.albedo[k] * e;
    }
    row[x] = exposure * sum * inv_s;
  }
}

// The sensor's grey levels, row by row, from the light `light(y, buffer)` gives for row y
// (pointing into `buffer`, a row of floats, or elsewhere).
template <typename Light>
cv::Mat SensorImage(int rows, int cols, const CameraSensor& sensor, std::uint64_t key, Light light) {
  sensor.Check();
  cv::Mat out(rows, cols, sensor.bits == 8 ? CV_8U : CV_16U);
  tbb::parallel_for(0, rows, [&](int y) {
    thread_local std::vector<float> buffer;
    buffer.resize(std::size_t(cols));
    const float* in = light(y, buffer.data());
    std::uint64_t seed = key ^ (0xD1B54A32D192ED03ull * std::uint64_t(y + 1));
    seed = SplitMix(seed);
    if (sensor.bits == 8) SensorRow(in, out.ptr<std::uint8_t>(y), cols, sensor, seed);
    else SensorRow(in, out.ptr<std::uint16_t>(y), cols, sensor, seed);
  });
  return out;
}

}  // namespace

cv::Mat RenderIrradiance(const ViewTrace& tr, const cv::Mat& emitted, const VirtualRigModel& rig) {
  SHERD_CHECK_INPUT(emitted.type() == CV_32F, "RenderIrradiance needs a prepared (float) pattern");
  if (rig.light.Any()) return LightIrradiance(tr, emitted, rig);
  cv::Mat out(tr.height, tr.width, CV_32F);
  tbb::parallel_for(0, tr.height, [&](int y) { IrradianceRow(tr, emitted, rig, y, out.ptr<float>(y)); });
  if (rig.sensor.defocus_px > 0)
    cv::GaussianBlur(out, out, cv::Size(0, 0), rig.sensor.defocus_px, rig.sensor.defocus_px, cv::BORDER_REPLICATE);
  return out;
}

cv::Mat ApplySensor(const cv::Mat& irradiance, const CameraSensor& sensor, std::uint64_t key) {
  SHERD_CHECK_INPUT(irradiance.type() == CV_32F, "ApplySensor needs a float irradiance image");
  return SensorImage(irradiance.rows, irradiance.cols, sensor, key,
                     [&](int y, float*) { return irradiance.ptr<float>(y); });
}

cv::Mat RenderFrame(const ViewTrace& tr, const cv::Mat& emitted, const VirtualRigModel& rig,
                    std::uint64_t view_key, std::uint64_t frame_key) {
  std::uint64_t s = rig.seed * 0x9E3779B97F4A7C15ull + view_key;
  const std::uint64_t a = SplitMix(s);
  s ^= frame_key * 0xC2B2AE3D27D4EB4Full;
  const std::uint64_t key = a ^ SplitMix(s);
  if (rig.sensor.defocus_px > 0 || rig.light.Any()) return ApplySensor(RenderIrradiance(tr, emitted, rig), rig.sensor, key);
  // Without a lens blur each row goes from light to grey levels at once: the same numbers as
  // the two steps, without a frame of floats written and read back.
  SHERD_CHECK_INPUT(emitted.type() == CV_32F, "RenderFrame needs a prepared (float) pattern");
  return SensorImage(tr.height, tr.width, rig.sensor, key, [&](int y, float* row) {
    IrradianceRow(tr, emitted, rig, y, row);
    return static_cast<const float*>(row);
  });
}

}  // namespace sherd
