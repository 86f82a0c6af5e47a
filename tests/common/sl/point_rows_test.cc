// SPDX-License-Identifier: GPL-3.0-or-later
// The triangulator's whole-row kernels against the rules written out pixel by pixel:
// random depths with gaps, every kind of neighbourhood, the image's edges.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "common/sl/calibration.h"
#include "common/sl/point_rows.h"
#include "common/sl/triangulate.h"

namespace sherd {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

// Rows of depths near 400 mm with steps, gaps (NaN) and single-pixel spikes.
std::vector<std::vector<float>> Depths(int width, int rows, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0, 1);
  std::vector<std::vector<float>> d(static_cast<std::size_t>(rows), std::vector<float>(static_cast<std::size_t>(width)));
  for (auto& row : d) {
    float level = 400;
    for (float& t : row) {
      const float r = unit(rng);
      if (r < 0.05f) level += 20 * (unit(rng) - 0.5f);  // a step
      t = r < 0.15f ? kNan : r < 0.18f ? level + 10 : level + 0.1f * unit(rng);
    }
  }
  return d;
}

// Triangulator::Keep's rule, one pixel at a time.
bool KeptReference(float t, float l, float r, float u, float d, float floor_mm, float slope) {
  if (std::isnan(t)) return false;
  const double tau = std::max(double(floor_mm), double(slope) * t);
  auto smooth = [&](float n) { return !std::isnan(n) && std::abs(n - t) <= tau; };
  auto jump = [&](float n) { return !std::isnan(n) && std::abs(n - t) > tau; };
  return (smooth(l) || smooth(r) || smooth(u) || smooth(d)) && !(jump(l) && !smooth(r)) && !(jump(r) && !smooth(l)) &&
         !(jump(u) && !smooth(d)) && !(jump(d) && !smooth(u));
}

TEST(PointRows, KeepFollowsTheRulePixelByPixel) {
  for (int width : {1, 2, 3, 17, 64, 301}) {
    const auto d = Depths(width, 3, unsigned(width));
    std::vector<std::uint8_t> keep(static_cast<std::size_t>(width));
    const int kept = RowKeep(width, d[0].data(), d[1].data(), d[2].data(), 0.5f, 0.01f, keep.data());
    int expected_kept = 0;
    for (int x = 0; x < width; ++x) {
      const float l = x > 0 ? d[1][x - 1] : kNan, r = x + 1 < width ? d[1][x + 1] : kNan;
      const bool expected = KeptReference(d[1][x], l, r, d[0][x], d[2][x], 0.5f, 0.01f);
      expected_kept += expected;
      EXPECT_EQ(keep[x], std::uint8_t(expected)) << "width " << width << ", x " << x;
    }
    EXPECT_EQ(kept, expected_kept) << "width " << width;
  }
}

// Three rows of a camera's unit rays, their depths, and a random keep mask.
struct Rows {
  int width;
  std::vector<float> rx[3], ry[3], rz[3];
  std::vector<std::vector<float>> depth;
  std::vector<std::vector<std::uint8_t>> keep;
  Rows(int w, unsigned seed) : width(w), depth(Depths(w, 3, seed)), keep(3) {
    std::mt19937 rng(seed + 1);
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < w; ++x) {
        const Eigen::Vector3f r = Eigen::Vector3f(0.001f * (x - w / 2), 0.001f * (y - 1) + 0.0003f * x, 1).normalized();
        rx[y].push_back(r.x()), ry[y].push_back(r.y()), rz[y].push_back(r.z());
        keep[y].push_back(!std::isnan(depth[y][x]) && rng() % 5 != 0);
      }
  }
  void Fill(int y, PointRow* row) const {
    FillPointRow(width, rx[y].data(), ry[y].data(), rz[y].data(), depth[y].data(), keep[y].data(), row);
  }
  Eigen::Vector3f Point(int x, int y) const {
    return Eigen::Vector3f(rx[y][x], ry[y][x], rz[y][x]) * depth[std::size_t(y)][std::size_t(x)];
  }
  bool Kept(int x, int y) const { return x >= 0 && x < width && keep[std::size_t(y)][std::size_t(x)]; }
};

// The normal as the triangulator computed it before it worked on whole rows.
Eigen::Vector3f NormalReference(const Rows& r, int x) {
  const Eigen::Vector3f p = r.Point(x, 1);
  const bool hl = r.Kept(x - 1, 1), hr = r.Kept(x + 1, 1), hu = r.Kept(x, 0), hd = r.Kept(x, 2);
  if (!(hl || hr) || !(hu || hd)) return -p.normalized();
  const Eigen::Vector3f dx = (hr ? r.Point(x + 1, 1) : p) - (hl ? r.Point(x - 1, 1) : p);
  const Eigen::Vector3f dy = (hd ? r.Point(x, 2) : p) - (hu ? r.Point(x, 0) : p);
  Eigen::Vector3f n = dy.cross(dx);
  if (n.dot(p) > 0) n = -n;
  return n.norm() > 0 ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f(-p.normalized());
}

TEST(PointRows, PointsAndNormalsMatchThePixelByPixelRule) {
  for (int width : {1, 2, 5, 33, 300}) {
    const Rows r(width, unsigned(100 + width));
    PointRow up(width), mid(width), down(width);
    r.Fill(0, &up);
    r.Fill(1, &mid);
    r.Fill(2, &down);
    std::vector<float> nx(width), ny(width), nz(width);
    RowNormals(width, up, mid, down, nx.data(), ny.data(), nz.data());
    EXPECT_EQ(mid.k.front(), 0.f);
    EXPECT_EQ(mid.k.back(), 0.f);
    for (int x = 0; x < width; ++x) {
      if (!r.Kept(x, 1)) {
        EXPECT_EQ(mid.k[x + 1], 0.f);
        EXPECT_EQ(mid.x[x + 1], 0.f) << "a dropped pixel's point must be zero, even with a NaN depth";
        continue;
      }
      const Eigen::Vector3f p = r.Point(x, 1), n = NormalReference(r, x);
      EXPECT_EQ(Eigen::Vector3f(mid.x[x + 1], mid.y[x + 1], mid.z[x + 1]), p);
      EXPECT_NEAR((Eigen::Vector3f(nx[x], ny[x], nz[x]) - n).norm(), 0, 1e-5) << "width " << width << ", x " << x ;
    }
  }
}

TEST(PointRows, GreyIsTheRadiometrysAlbedo) {
  const Rows r(40, 7);
  PointRow mid(40);
  std::vector<std::uint8_t> all(40, 1);
  std::vector<float> flat(40, 400);
  FillPointRow(40, r.rx[1].data(), r.ry[1].data(), r.rz[1].data(), flat.data(), all.data(), &mid);
  Radiometry rad;
  rad.white_level = 200;
  rad.reference_mm = 350;
  std::vector<float> nx(40, 0), ny(40, 0.3f), nz(40, -1), contrast(40);
  for (int x = 0; x < 40; ++x) {
    const float len = std::hypot(ny[x], nz[x]);
    ny[x] /= len, nz[x] /= len, contrast[x] = 3.0f * x;
  }
  for (double falloff : {0.0, 2.0, 1.3}) {
    rad.falloff = falloff;
    ShadingModel m;
    m.scale = float(1 / (rad.white_level * 1.25));
    m.inv_ref2 = float(1 / (rad.reference_mm * rad.reference_mm));
    m.half_falloff = float(falloff / 2);
    m.min_cos = 0.15f;
    const Eigen::Vector3d light(60, -5, 0);
    for (int i = 0; i < 3; ++i) m.light[i] = float(light[i]);
    std::vector<std::uint8_t> grey(40);
    RowGrey(40, m, mid, nx.data(), ny.data(), nz.data(), contrast.data(), grey.data());
    for (int x = 0; x < 40; ++x) {
      const Eigen::Vector3d p(mid.x[x + 1], mid.y[x + 1], mid.z[x + 1]), n(nx[x], ny[x], nz[x]);
      const double d = (light - p).norm(), cos_i = std::max(n.dot(light - p) / d, 0.15);
      const double albedo = AlbedoFromContrast(rad, 1.25, contrast[x], d, cos_i);
      EXPECT_NEAR(grey[x], std::clamp(albedo * 255, 0.0, 255.0), 0.51) << "falloff " << falloff << ", x " << x;
    }
  }
}

// The closed form over whole rows against the per-pixel cut of each ray with its column's
// plane (DepthForColumn), with and without the row check.
TEST(PointRows, DepthsInClosedFormMatchThePerPixelCut) {
  Calibration cal;
  CameraCalibration cam;
  cam.intrinsics = {320, 240, 400, 400, 160, 120, {}};
  cam.camera_from_projector = Rigid3d(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  cam.camera_from_projector.translation() = Eigen::Vector3d(-120, 4, 10);
  cal.cameras.push_back(cam);
  cal.projector = {640, 400, 700, 700, 320, 200, {}};
  const Triangulator tri(cal);
  DecodedView dec;
  dec.width = 320, dec.height = 240, dec.rows = true;
  dec.u.create(240, 320, CV_32F);
  dec.v.create(240, 320, CV_32F);
  dec.modulation = cv::Mat(240, 320, CV_32F, cv::Scalar(10));
  dec.flags = cv::Mat(240, 320, CV_8U, cv::Scalar(0));
  // The projector's pixels of a plane 400 mm away, with a band of wrong rows and a gap.
  const Rigid3d projector_from_camera = cam.camera_from_projector.inverse();
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      Eigen::Vector3d ray;
      ASSERT_TRUE(cam.intrinsics.Unproject(Eigen::Vector2d(x, y), &ray));
      Eigen::Vector2d px(-1, -1);
      cal.projector.Project(projector_from_camera * (ray * (400 / ray.z())), &px);
      dec.u.at<float>(y, x) = x % 50 == 7 ? kNan : float(px.x());
      dec.v.at<float>(y, x) = float(px.y() + (y > 200 ? 3.0 : 0.0));
    }
  const PointMap pm = tri.Triangulate(dec);
  long compared = 0;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      const float z = pm.depth.at<float>(y, x);
      double t = 0;
      const bool expected = !std::isnan(dec.u.at<float>(y, x)) && y <= 200 &&
                            tri.DepthForColumn(x, y, dec.u.at<float>(y, x), &t);
      ASSERT_EQ(!std::isnan(z), expected) << x << ", " << y;
      if (expected) {
        EXPECT_NEAR(z, t, 1e-4 * t);
        ++compared;
      }
    }
  EXPECT_GT(compared, 60000);
}

}  // namespace
}  // namespace sherd
