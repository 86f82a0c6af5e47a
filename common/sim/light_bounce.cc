// SPDX-License-Identifier: GPL-3.0-or-later
// The per-view geometry of rig.light: each pixel's lens blur, and one
// diffuse bounce as a transport from projector blocks to a grid of camera pixels.
//
// The bounce: a block of b x b projector pixels lights a patch y of solid angle
// Omega = b^2 / (fx fy) cos^3(off-axis) at distance d, area Omega d^2 / cos(theta_y), under
// irradiance gain cos(theta_y) times the block's mean level; the patch leaves
// B dA = albedo_y gain Omega d^2 of flux per unit level (the cosines cancel), Lambertian.
// A point x it sees gets irradiance B dA cos(theta_x) cos(theta'_y) / (pi r^2), r at least
// the patch's size; the camera sees albedo_x times that. Interreflection is smooth, so
// receivers every 16 camera pixels and blocks of 32 projector pixels resolve it.
#include <tbb/parallel_for.h>

#include <cmath>
#include <numbers>

#include "common/sim/render.h"

namespace sherd {
namespace {

constexpr int kReceiverStep = 16;
constexpr int kBlockPx = 32;

struct Source {
  Eigen::Vector3d point, normal;  // object frame, the normal facing the projector
  double flux = 0;                // per unit of the block's level
  double min_r2 = 0;              // the patch's area: nearer than its size is the patch itself
};

std::vector<Source> TraceSources(const Scene& scene, const VirtualRigModel& rig, const Rigid3d& object_from_camera,
                                 cv::Size blocks) {
  const PinholeCamera& p = rig.projector.intrinsics;
  const Rigid3d object_from_projector = object_from_camera * rig.camera_from_projector;
  std::vector<Source> sources(std::size_t(blocks.area()));
  tbb::parallel_for(0, blocks.area(), [&](int i) {
    const Eigen::Vector2d px((i % blocks.width + 0.5) * kBlockPx - 0.5, (i / blocks.width + 0.5) * kBlockPx - 0.5);
    Eigen::Vector3d dir;
    if (!p.Unproject(px, &dir)) return;
    const double omega = double(kBlockPx) * kBlockPx / (p.fx * p.fy) * std::pow(dir.normalized().z(), 3);
    Ray ray{object_from_projector.translation(), (object_from_projector.linear() * dir).normalized(), 0, 1e30};
    Hit h;
    if (!scene.Intersect(ray, &h)) return;
    Source& s = sources[std::size_t(i)];
    s.point = h.point;
    s.normal = h.normal.dot(ray.direction) > 0 ? -h.normal : h.normal;
    s.flux = h.albedo * rig.projector.GainAt(h.t) * omega * h.t * h.t;
    s.min_r2 = omega * h.t * h.t;
  });
  return sources;
}

std::vector<std::pair<int, float>> ReceiverWeights(const Scene& scene, const Eigen::Vector3d& x,
                                                   const Eigen::Vector3d& n, const std::vector<Source>& sources,
                                                   double strength) {
  std::vector<std::pair<int, float>> w;
  constexpr double eps = 1e-3;
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const Source& s = sources[i];
    if (!(s.flux > 0)) continue;
    const Eigen::Vector3d r = s.point - x;
    const double dist = r.norm();
    if (!(dist > 10 * eps)) continue;
    const Eigen::Vector3d dir = r / dist;
    const double cos_x = n.dot(dir), cos_y = -s.normal.dot(dir);
    if (cos_x <= 0 || cos_y <= 0) continue;
    if (scene.Occluded(Ray{x + eps * n, dir, eps, dist - 2 * eps})) continue;
    const double k = strength * s.flux * cos_x * cos_y / (std::numbers::pi * std::max(dist * dist, s.min_r2));
    w.emplace_back(int(i), float(k));
  }
  return w;
}

Bounce TraceBounce(const Scene& scene, const VirtualRigModel& rig, const Rigid3d& camera_from_object,
                   const ViewTrace& tr) {
  Bounce b;
  b.step = kReceiverStep;
  b.cols = (tr.width + b.step - 1) / b.step, b.rows = (tr.height + b.step - 1) / b.step;
  const PinholeCamera& p = rig.projector.intrinsics;
  b.blocks = cv::Size((p.width + kBlockPx - 1) / kBlockPx, (p.height + kBlockPx - 1) / kBlockPx);
  const Rigid3d object_from_camera = camera_from_object.inverse();
  const std::vector<Source> sources = TraceSources(scene, rig, object_from_camera, b.blocks);
  b.weights.resize(std::size_t(b.cols) * b.rows);
  std::vector<char> surface(b.weights.size(), 0);
  tbb::parallel_for(0, b.cols * b.rows, [&](int i) {
    const int x = std::min(tr.width - 1, (i % b.cols) * b.step + b.step / 2);
    const int y = std::min(tr.height - 1, (i / b.cols) * b.step + b.step / 2);
    const cv::Vec3d pc = tr.points.at<cv::Vec3d>(y, x);
    if (!std::isfinite(pc[0])) return;
    surface[std::size_t(i)] = 1;
    const cv::Vec3f nc = tr.normals.at<cv::Vec3f>(y, x);
    const Eigen::Vector3d point = object_from_camera * Eigen::Vector3d(pc[0], pc[1], pc[2]);
    const Eigen::Vector3d normal = object_from_camera.linear() * Eigen::Vector3d(nc[0], nc[1], nc[2]);
    b.weights[std::size_t(i)] = ReceiverWeights(scene, point, normal.normalized(), sources, rig.light.interreflection);
  });
  b.surface.assign(surface.begin(), surface.end());
  return b;
}

// Per pixel, from its true depth: `sigma(z)` in pixels, 0 where nothing was hit.
template <typename F>
cv::Mat PerPixel(const ViewTrace& tr, F sigma) {
  cv::Mat m(tr.height, tr.width, CV_32F);
  tbb::parallel_for(0, tr.height, [&](int y) {
    for (int x = 0; x < tr.width; ++x) m.at<float>(y, x) = float(sigma(tr.points.at<cv::Vec3d>(y, x)[2]));
  });
  return m;
}

}  // namespace

void TraceLight(const Scene& scene, const VirtualRigModel& rig, const Rigid3d& camera_from_object, ViewTrace* tr) {
  const LightTransport& l = rig.light;
  const double fx = rig.camera.fx, focus = CameraFocusMm(rig);
  if (l.camera_aperture_mm > 0)
    tr->camera_blur = PerPixel(*tr, [&](double z) { return DefocusSigmaPx(l.camera_aperture_mm, fx, focus, z); });
  if (l.interreflection > 0) tr->bounce = TraceBounce(scene, rig, camera_from_object, *tr);
}

}  // namespace sherd
