// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A scene of surfaces in the object frame and a ray caster over it. Triangle meshes go
// into an Embree BVH (float), and every hit is then recomputed in double precision on the
// triangle Embree found, so depth is exact to double rounding rather than to float's
// ~3e-5 mm at 400 mm. Analytic spheres, rectangles and discs (test targets, calibration
// boards, the platter) are intersected exactly in double.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/geometry/transform.h"

namespace sherd {

// What a surface is, for ground-truth masks.
enum class SurfaceLabel : std::uint8_t { kNone = 0, kObject = 1, kPlatter = 2, kBoard = 3 };

// An image printed over a rectangle (a calibration board): 0 black, 255 white; row 0 along
// the rectangle's -y edge, column 0 along its -x edge. Looked up texel by texel, as sharp as
// a print; a camera's supersampling integrates it over each pixel.
struct PrintedImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> values;  // row-major
};

struct Material {
  double albedo = 0.6;            // diffuse reflectance in [0, 1]
  bool use_vertex_colors = false; // meshes: albedo = luminance of interpolated vertex colours
  // Checkerboard on rectangles (calibration boards): squares of `checker_mm` alternate
  // between albedo and checker_albedo, with a corner at the rectangle's centre.
  double checker_mm = 0;
  double checker_albedo = 0.05;
  // Rectangles: a print, white at albedo and black at checker_albedo (then checker_mm is unused).
  std::shared_ptr<const PrintedImage> print;
  SurfaceLabel label = SurfaceLabel::kObject;
};

struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;  // unit length
  double tmin = 0;
  double tmax = 1e30;
};

struct Hit {
  double t = 0;
  Eigen::Vector3d point;
  Eigen::Vector3d normal;  // geometric, unit, as oriented by the surface (not by the ray)
  double albedo = 0;
  Eigen::Vector3f rgb = Eigen::Vector3f::Constant(-1);  // a coloured mesh's colour (0..1), else < 0: grey
  int surface = -1;        // index of the surface hit
  SurfaceLabel label = SurfaceLabel::kNone;
};

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;

  // Each returns the surface index. Meshes are placed with object_from_mesh.
  int AddMesh(const TriangleMesh& mesh, const Rigid3d& object_from_mesh, const Material& material);
  int AddSphere(const Eigen::Vector3d& center, double radius, const Material& material);
  // A rectangle in the z = 0 plane of its own frame, normal +z, |x| <= half_x, |y| <= half_y.
  int AddRectangle(const Rigid3d& object_from_rect, double half_x, double half_y, const Material& material);
  int AddDisc(const Rigid3d& object_from_disc, double radius, const Material& material);

  // Builds the BVH; call after adding surfaces and before tracing. Idempotent.
  void Commit();
  std::size_t TriangleCount() const;
  BoundingBox Bounds(SurfaceLabel label) const;

  // Nearest hit with t in (tmin, tmax). Thread-safe after Commit().
  bool Intersect(const Ray& ray, Hit* hit) const;
  // Any hit with t in (tmin, tmax).
  bool Occluded(const Ray& ray) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sherd
