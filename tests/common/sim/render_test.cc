// SPDX-License-Identifier: GPL-3.0-or-later
// The image formation model against its formula, shadows, noise statistics.
#include "common/sim/render.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "common/base/error.h"

namespace sherd {
namespace {

// Object frame = camera frame; a plane facing the camera at 400 mm.
struct Bench {
  VirtualRigModel rig = VirtualRigModel::Default();
  Scene scene;
  Rigid3d camera_from_plane = Rigid3d::Identity();
  double albedo = 0.5;
  Bench() {
    rig.camera_from_turntable = Rigid3d::Identity();
    camera_from_plane.linear() =
        (Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())).toRotationMatrix();
    camera_from_plane.translation() = Eigen::Vector3d(0, 0, 400);
  }
  void AddPlane() {
    Material m;
    m.albedo = albedo;
    scene.AddRectangle(camera_from_plane, 400, 400, m);
  }
};

cv::Mat Ramp(const PinholeCamera& p) {
  cv::Mat m(p.height, p.width, CV_32F);
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x) m.at<float>(y, x) = (x + 0.5f) / p.width;
  return m;
}

TEST(Render, IntensityFollowsTheFormula) {
  Bench b;
  b.AddPlane();
  b.scene.Commit();
  b.rig.ambient = 0.1;
  b.rig.projector.gain = 0.9;
  b.rig.sensor.read_noise_dn = 0;
  b.rig.sensor.bits = 16;
  b.rig.sensor.exposure = 1.2;
  const ViewTrace tr = TraceView(b.scene, b.rig, Rigid3d::Identity());
  const cv::Mat frame = RenderFrame(tr, PreparePattern(Ramp(b.rig.projector.intrinsics), b.rig.projector), b.rig, 0, 0);
  const Rigid3d projector_from_camera = b.rig.camera_from_projector.inverse();
  const Eigen::Vector3d c_proj = b.rig.camera_from_projector.translation();
  const Eigen::Vector3d n = b.camera_from_plane.linear().col(2);
  int lit = 0, checked = 0;
  for (int y = 0; y < tr.height; y += 5)
    for (int x = 0; x < tr.width; x += 5) {
      const cv::Vec3d pc = tr.points.at<cv::Vec3d>(y, x);
      const Eigen::Vector3d p(pc[0], pc[1], pc[2]);
      Eigen::Vector2d uv;
      const bool in = b.rig.projector.intrinsics.Project(projector_from_camera * p, &uv) &&
                      uv.x() > 1 && uv.x() < b.rig.projector.intrinsics.width - 2 && uv.y() > 1 &&
                      uv.y() < b.rig.projector.intrinsics.height - 2;
      const double cos_theta = n.dot((c_proj - p).normalized());
      const double pattern = in ? (uv.x() + 0.5) / b.rig.projector.intrinsics.width : 0;
      const double E = b.albedo * (b.rig.ambient + (in ? b.rig.projector.gain * pattern * cos_theta : 0));
      const double expected = std::min(1.0, b.rig.sensor.exposure * E) * 65535;
      const bool edge = in != (tr.lit_mask.at<std::uint8_t>(y, x) != 0);
      if (edge) continue;  // within a pixel of the projector's border
      EXPECT_NEAR(frame.at<std::uint16_t>(y, x), expected, 1.0) << x << "," << y;
      lit += in;
      ++checked;
    }
  EXPECT_GT(lit, 10000);
  EXPECT_GT(checked - lit, 1000) << "some pixels must lie outside the projector's field";
}

TEST(Render, ShadowedPixelsGetOnlyAmbient) {
  Bench b;
  b.AddPlane();
  // A ball between the projector and the plane casts a shadow the camera sees beside it.
  const Eigen::Vector3d ball(0, 0, 330);
  b.scene.AddSphere(ball, 15, Material{});
  b.scene.Commit();
  b.rig.ambient = 0.2;
  b.rig.sensor.read_noise_dn = 0;
  b.rig.sensor.bits = 16;
  b.rig.sensor.exposure = 1.2;
  const ViewTrace tr = TraceView(b.scene, b.rig, Rigid3d::Identity());
  const auto& proj = b.rig.projector.intrinsics;
  const cv::Mat white = PreparePattern(cv::Mat(proj.height, proj.width, CV_8U, cv::Scalar(255)), b.rig.projector);
  const cv::Mat frame = RenderFrame(tr, white, b.rig, 0, 0);
  const Eigen::Vector3d c_proj = b.rig.camera_from_projector.translation();
  const Rigid3d projector_from_camera = b.rig.camera_from_projector.inverse();
  int shadowed = 0, lit = 0;
  for (int y = 0; y < tr.height; y += 2)
    for (int x = 0; x < tr.width; x += 2) {
      const cv::Vec3d pc = tr.points.at<cv::Vec3d>(y, x);
      const Eigen::Vector3d p(pc[0], pc[1], pc[2]);
      if ((p - ball).norm() < 15.5) continue;  // on the ball
      Eigen::Vector2d uv;
      if (!proj.Project(projector_from_camera * p, &uv) || !proj.InImage(uv)) continue;
      // Closed form: does the segment to the projector pass through the ball?
      const Eigen::Vector3d d = (c_proj - p).normalized();
      const double t = (ball - p).dot(d), miss = ((p + t * d) - ball).norm();
      if (std::abs(miss - 15) < 0.2) continue;  // the penumbra's pixel-wide rim
      const bool in_shadow = t > 0 && miss < 15;
      EXPECT_EQ(tr.lit_mask.at<std::uint8_t>(y, x) == 0, in_shadow) << x << "," << y;
      if (in_shadow) {
        EXPECT_NEAR(frame.at<std::uint16_t>(y, x), b.rig.sensor.exposure * b.albedo * b.rig.ambient * 65535, 1.0);
        ++shadowed;
      } else {
        EXPECT_GT(frame.at<std::uint16_t>(y, x), b.rig.sensor.exposure * b.albedo * (b.rig.ambient + 0.5) * 65535);
        ++lit;
      }
    }
  EXPECT_GT(shadowed, 500);
  EXPECT_GT(lit, 10000);
}

TEST(Render, ReadNoiseHasTheConfiguredSigma) {
  Bench b;
  b.AddPlane();
  b.scene.Commit();
  b.rig.sensor.read_noise_dn = 2.0;
  const ViewTrace tr = TraceView(b.scene, b.rig, Rigid3d::Identity());
  const auto& proj = b.rig.projector.intrinsics;
  const cv::Mat grey = PreparePattern(cv::Mat(proj.height, proj.width, CV_32F, cv::Scalar(0.4)), b.rig.projector);
  const cv::Mat clean = RenderIrradiance(tr, grey, b.rig) * 255.0;
  const cv::Mat noisy = RenderFrame(tr, grey, b.rig, 3, 4);
  double sum = 0, sum2 = 0;
  long n = 0;
  for (int y = 0; y < tr.height; ++y)
    for (int x = 0; x < tr.width; ++x) {
      const float c = clean.at<float>(y, x);
      if (c < 20 || c > 235) continue;  // away from clipping
      const double d = noisy.at<std::uint8_t>(y, x) - c;
      sum += d;
      sum2 += d * d;
      ++n;
    }
  ASSERT_GT(n, 100000);
  const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0, 0.02);
  // Quantisation adds 1/12 of a level squared to the variance.
  EXPECT_NEAR(sigma, std::sqrt(4.0 + 1.0 / 12), 0.03);
}

TEST(Render, ReadNoiseIsNormalInItsTails) {
  // 16 bits and a wide sigma, so quantisation does not blur the shape: a normal puts 31.7 %,
  // 4.55 % and 0.27 % of draws beyond 1, 2 and 3 sigma (a sum of uniforms would put 0.1 %
  // beyond 3).
  CameraSensor s;
  s.bits = 16;
  s.read_noise_dn = 500;
  const cv::Mat out = ApplySensor(cv::Mat(500, 1000, CV_32F, cv::Scalar(0.5)), s, 7);
  const double centre = 0.5 * 65535;
  std::array<long, 3> beyond{};
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      const double z = std::abs(out.at<std::uint16_t>(y, x) - centre) / s.read_noise_dn;
      for (int k = 0; k < 3; ++k) beyond[k] += z > k + 1;
    }
  const double n = double(out.total());
  EXPECT_NEAR(beyond[0] / n, 0.3173, 0.003);
  EXPECT_NEAR(beyond[1] / n, 0.0455, 0.0015);
  EXPECT_NEAR(beyond[2] / n, 0.0027, 0.0004);
}

TEST(Render, OnePassFrameIsTheLightThenTheSensor) {
  // Without noise or blur, RenderFrame's single pass must give RenderIrradiance's light at
  // the sensor's grey levels.
  Bench b;
  b.AddPlane();
  b.scene.Commit();
  b.rig.sensor.read_noise_dn = 0;
  const ViewTrace tr = TraceView(b.scene, b.rig, Rigid3d::Identity());
  const auto& proj = b.rig.projector.intrinsics;
  cv::Mat stripes(proj.height, proj.width, CV_8U);
  for (int x = 0; x < proj.width; ++x) stripes.col(x).setTo((x / 7) % 2 ? 255 : 30);
  const cv::Mat emitted = PreparePattern(stripes, b.rig.projector);
  const cv::Mat two_steps = ApplySensor(RenderIrradiance(tr, emitted, b.rig), b.rig.sensor, 0);
  const cv::Mat one_pass = RenderFrame(tr, emitted, b.rig, 1, 2);
  EXPECT_EQ(cv::norm(one_pass, two_steps, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(one_pass, cv::NORM_L1), 0);
}

TEST(Render, ShotNoiseVarianceGrowsWithSignal) {
  CameraSensor s;
  s.read_noise_dn = 0;
  s.full_well_e = 4000;
  s.bits = 16;
  for (double level : {0.1, 0.4, 0.8}) {
    const cv::Mat irr(400, 400, CV_32F, cv::Scalar(level));
    const cv::Mat out = ApplySensor(irr, s, 99);
    cv::Scalar mean, dev;
    cv::meanStdDev(out, mean, dev);
    const double sigma = dev[0] / 65535, expected = std::sqrt(level / s.full_well_e);
    EXPECT_NEAR(mean[0] / 65535, level, 1e-3);
    EXPECT_NEAR(sigma / expected, 1.0, 0.02) << "signal " << level;
  }
}

TEST(Render, NoiseIsDeterministicPerKey) {
  CameraSensor s;
  const cv::Mat irr(64, 64, CV_32F, cv::Scalar(0.5));
  const cv::Mat a = ApplySensor(irr, s, 1), b = ApplySensor(irr, s, 1), c = ApplySensor(irr, s, 2);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0);
}

TEST(Render, ProjectorGammaAndSaturation) {
  ProjectorOptics p = VirtualRigModel::Default().projector;
  p.gamma = 2.2;
  const auto& k = p.intrinsics;
  const cv::Mat e = PreparePattern(cv::Mat(k.height, k.width, CV_32F, cv::Scalar(0.5)), p);
  EXPECT_NEAR(e.at<float>(10, 10), std::pow(0.5, 2.2), 1e-6);
  CameraSensor s;
  s.read_noise_dn = 0;
  const cv::Mat out = ApplySensor(cv::Mat(8, 8, CV_32F, cv::Scalar(3.0)), s, 0);
  EXPECT_EQ(out.at<std::uint8_t>(3, 3), 255);
  EXPECT_THROW(PreparePattern(cv::Mat(10, 10, CV_8U), p), InputError);
}

TEST(Render, SupersamplingMixesPixelsAtEdges) {
  // A sphere on a dark background: with 4x4 rays per pixel the rim pixels take values
  // between the two surfaces, as a real camera's do.
  VirtualRigModel rig = VirtualRigModel::Default();
  rig.camera_from_turntable = Rigid3d::Identity();
  rig.sensor.read_noise_dn = 0;
  rig.sensor.exposure = 1;
  rig.sensor.supersampling = 4;
  // A quarter of the sensor each way (16 rays a pixel over the full one is a sanitizer
  // build's minute and a half); the sphere still spans a hundred pixels.
  rig.camera.width = 320, rig.camera.height = 256;
  rig.camera.fx = rig.camera.fy = 450;
  rig.camera.cx = 159.5, rig.camera.cy = 127.5;
  Scene scene;
  Material m;
  m.albedo = 1.0;
  scene.AddSphere({0, 0, 400}, 50, m);
  scene.Commit();
  const ViewTrace tr = TraceView(scene, rig, Rigid3d::Identity());
  EXPECT_EQ(tr.samples, 16);
  rig.ambient = 0.5;
  const auto& k = rig.projector.intrinsics;
  const cv::Mat black = PreparePattern(cv::Mat(k.height, k.width, CV_8U, cv::Scalar(0)), rig.projector);
  const cv::Mat f = RenderFrame(tr, black, rig, 0, 0);
  int mixed = 0;
  for (int x = 0; x < f.cols; ++x) {
    const int v = f.at<std::uint8_t>(f.rows / 2, x);
    mixed += v > 5 && v < 122;
  }
  EXPECT_GE(mixed, 2);  // one rim pixel on each side
}

TEST(Render, RigModelChecks) {
  VirtualRigModel rig = VirtualRigModel::Default();
  EXPECT_NO_THROW(rig.Check());
  rig.sensor.bits = 9;
  EXPECT_THROW(rig.Check(), InputError);
  RigLayout l;
  l.triangulation_deg = 0;
  EXPECT_THROW(VirtualRigModel::Default(l), InputError);
  // The default rig's projector sits ~20 degrees from the camera as seen from the aim point.
  const VirtualRigModel d = VirtualRigModel::Default();
  const Eigen::Vector3d aim_cam = d.camera_from_turntable * Eigen::Vector3d(0, 0, 70);
  const Eigen::Vector3d to_cam = -aim_cam, to_proj = d.camera_from_projector.translation() - aim_cam;
  EXPECT_NEAR(std::acos(to_cam.normalized().dot(to_proj.normalized())) * 180 / M_PI, 20, 1e-6);
  EXPECT_NEAR(aim_cam.norm(), 400, 1e-9);
}

}  // namespace
}  // namespace sherd
