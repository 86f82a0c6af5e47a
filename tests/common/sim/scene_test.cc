// SPDX-License-Identifier: GPL-3.0-or-later
// Depth maps of analytic targets against closed-form answers.
#include "common/sim/scene.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/sim/render.h"

namespace sherd {
namespace {

// Object frame = camera frame, so the truth is directly comparable.
VirtualRigModel Rig() {
  VirtualRigModel rig = VirtualRigModel::Default();
  rig.camera_from_turntable = Rigid3d::Identity();
  return rig;
}

// A plane n.X = D in the camera frame, built from a pose.
struct PlaneCase {
  Rigid3d camera_from_plane;
  Eigen::Vector3d n() const { return camera_from_plane.linear().col(2); }
  double D() const { return n().dot(camera_from_plane.translation()); }
};

Rigid3d TiltedPose(double ax, double ay, const Eigen::Vector3d& t) {
  Rigid3d p = Rigid3d::Identity();
  // The plane's +z faces the camera (towards -z of the camera frame), tilted.
  p.linear() = (Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = t;
  return p;
}

// Depth along the ray through pixel (x, y) of an undistorted camera, in long double.
long double PlaneDepth(const PinholeCamera& c, int x, int y, const PlaneCase& pl) {
  const long double rx = (x - c.cx) / (long double)c.fx, ry = (y - c.cy) / (long double)c.fy;
  const Eigen::Vector3d n = pl.n();
  return (long double)pl.D() / (n.x() * rx + n.y() * ry + (long double)n.z());
}

void ExpectPlaneExact(bool as_mesh) {
  const VirtualRigModel rig = Rig();
  const PlaneCase pl{TiltedPose(0.35, -0.2, {7.3, -4.1, 412.9})};
  Scene scene;
  Material m;
  if (as_mesh) {
    TriangleMesh quad;
    quad.vertices = {{-300, -300, 0}, {300, -300, 0}, {300, 300, 0}, {-300, 300, 0}};
    quad.triangles = {{0, 1, 2}, {0, 2, 3}};
    scene.AddMesh(quad, pl.camera_from_plane, m);
  } else {
    scene.AddRectangle(pl.camera_from_plane, 300, 300, m);
  }
  scene.Commit();
  const ViewTrace tr = TraceView(scene, rig, Rigid3d::Identity());
  double worst = 0;
  int checked = 0;
  for (int y = 0; y < tr.height; y += 7)
    for (int x = 0; x < tr.width; x += 7) {
      const cv::Vec3d p = tr.points.at<cv::Vec3d>(y, x);
      ASSERT_FALSE(std::isnan(p[2])) << x << "," << y;
      worst = std::max(worst, double(std::abs(p[2] - PlaneDepth(rig.camera, x, y, pl))));
      ++checked;
    }
  EXPECT_GT(checked, 20000);
  EXPECT_LT(worst, 1e-6) << (as_mesh ? "mesh" : "analytic") << " plane depth error (mm)";
}

TEST(Scene, AnalyticPlaneDepthIsExact) { ExpectPlaneExact(false); }
TEST(Scene, MeshPlaneDepthIsExactDespiteFloatBvh) { ExpectPlaneExact(true); }

TEST(Scene, SphereDepthIsExact) {
  const VirtualRigModel rig = Rig();
  const Eigen::Vector3d c(12.5, -8.25, 395.0);
  const double R = 60;
  Scene scene;
  scene.AddSphere(c, R, Material{});
  scene.Commit();
  const ViewTrace tr = TraceView(scene, rig, Rigid3d::Identity());
  double worst = 0;
  int hits = 0, misses_ok = 0;
  for (int y = 0; y < tr.height; y += 3)
    for (int x = 0; x < tr.width; x += 3) {
      const long double rx = (x - rig.camera.cx) / (long double)rig.camera.fx;
      const long double ry = (y - rig.camera.cy) / (long double)rig.camera.fy;
      const long double len = std::sqrt(rx * rx + ry * ry + 1);
      const long double dx = rx / len, dy = ry / len, dz = 1 / len;
      const long double b = dx * c.x() + dy * c.y() + dz * c.z();
      const long double disc = b * b - ((long double)c.squaredNorm() - R * R);
      const cv::Vec3d p = tr.points.at<cv::Vec3d>(y, x);
      if (disc < 0) {
        EXPECT_TRUE(std::isnan(p[2]));
        ++misses_ok;
        continue;
      }
      if (disc < 1e-3) continue;  // grazing: a pixel's ray can go either way
      const long double z = (b - std::sqrt(disc)) * dz;
      ASSERT_FALSE(std::isnan(p[2]));
      worst = std::max(worst, double(std::abs(p[2] - z)));
      ++hits;
    }
  EXPECT_GT(hits, 5000);
  EXPECT_GT(misses_ok, 5000);
  EXPECT_LT(worst, 1e-6) << "sphere depth error (mm)";
}

TEST(Scene, NearestSurfaceWinsAndOcclusion) {
  Scene scene;
  Material far, near;
  far.label = SurfaceLabel::kPlatter;
  Rigid3d at = Rigid3d::Identity();
  at.translation() = Eigen::Vector3d(0, 0, 500);
  scene.AddRectangle(at, 100, 100, far);
  scene.AddSphere({0, 0, 300}, 10, near);
  scene.Commit();
  Hit h;
  ASSERT_TRUE(scene.Intersect({{0, 0, 0}, {0, 0, 1}}, &h));
  EXPECT_NEAR(h.t, 290, 1e-12);
  EXPECT_EQ(h.label, SurfaceLabel::kObject);
  EXPECT_TRUE(scene.Occluded({{0, 0, 0}, {0, 0, 1}, 0, 400}));
  EXPECT_FALSE(scene.Occluded({{0, 0, 0}, {0, 0, 1}, 0, 280}));
  ASSERT_TRUE(scene.Intersect({{50, 0, 0}, {0, 0, 1}}, &h));
  EXPECT_NEAR(h.t, 500, 1e-12);
  EXPECT_EQ(h.label, SurfaceLabel::kPlatter);
  EXPECT_FALSE(scene.Intersect({{150, 0, 0}, {0, 0, 1}}, &h));
}

TEST(Scene, CheckerTexture) {
  Scene scene;
  Material board;
  board.albedo = 0.9;
  board.checker_mm = 10;
  board.checker_albedo = 0.1;
  Rigid3d at = Rigid3d::Identity();
  at.translation() = Eigen::Vector3d(0, 0, 100);
  scene.AddRectangle(at, 50, 50, board);
  scene.Commit();
  Hit h;
  ASSERT_TRUE(scene.Intersect({{5, 5, 0}, {0, 0, 1}}, &h));
  EXPECT_EQ(h.albedo, 0.9);
  ASSERT_TRUE(scene.Intersect({{15, 5, 0}, {0, 0, 1}}, &h));
  EXPECT_EQ(h.albedo, 0.1);
  ASSERT_TRUE(scene.Intersect({{-5, 5, 0}, {0, 0, 1}}, &h));
  EXPECT_EQ(h.albedo, 0.1);
}

}  // namespace
}  // namespace sherd
