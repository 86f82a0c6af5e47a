// SPDX-License-Identifier: GPL-3.0-or-later
#include "host/synthetic/viewpoint_scans.h"

#include <cmath>
#include <random>

#include "common/sl/patterns.h"
#include "common/sl/view_pipeline.h"

namespace sherd {

std::vector<Rigid3d> ViewpointsAround(const Eigen::Vector3d& target, int n, double standoff_mm, double min_elevation_deg,
                                      std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> roll(-M_PI, M_PI);
  const double golden = M_PI * (3 - std::sqrt(5.0)), z_min = std::sin(min_elevation_deg * M_PI / 180);
  std::vector<Rigid3d> poses;
  for (int k = 0; k < n; ++k) {
    const double z = z_min + (1 - z_min) * (k + 0.5) / n, r = std::sqrt(1 - z * z), a = golden * k;
    const Eigen::Vector3d eye = target + standoff_mm * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z);
    // An up vector that is never along the line of sight, turned by the roll about it.
    const Eigen::Vector3d sight = (target - eye).normalized();
    const Eigen::Vector3d side = sight.unitOrthogonal();
    const double t = roll(rng);
    poses.push_back(LookAt(eye, target, std::cos(t) * side + std::sin(t) * sight.cross(side)));
  }
  return poses;
}

PointCloud ScanFromViewpoint(const ObjectScene& scene, const VirtualRigModel& rig, const Rigid3d& object_from_camera,
                             std::uint64_t view_key) {
  const PatternSet set = MakePatternSet({});
  const ViewTrace trace = TraceView(scene.scene, rig, object_from_camera.inverse());
  std::vector<cv::Mat> frames;
  for (std::size_t k = 0; k < set.frames.size(); ++k)
    frames.push_back(RenderFrame(trace, PreparePattern(RenderPattern(set, k), rig.projector), rig, view_key, k));
  const Triangulator tri(rig.TrueCalibration());
  return ProcessView(set, frames, rig.sensor.bits, tri).map.cloud;
}

}  // namespace sherd
