// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sim/board_poses.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "common/base/error.h"

namespace sherd {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

double VisibleShare(const PinholeCamera& cam, const Rigid3d& cam_from_board, const BoardSpec& b) {
  int in = 0;
  for (int id = 0; id < b.CornerCount(); ++id) {
    Eigen::Vector2d px;
    if (cam.Project(cam_from_board * b.Corner(id), &px) && px.x() > 8 && px.y() > 8 && px.x() < cam.width - 9 &&
        px.y() < cam.height - 9)
      ++in;
  }
  return double(in) / b.CornerCount();
}

// Every outer corner of the card above the platter's plane, so the platter hides nothing.
bool AbovePlatter(const VirtualRigModel& rig, const Rigid3d& cam_from_board, const BoardSpec& b) {
  const Rigid3d turntable_from_board = rig.camera_from_turntable.inverse() * cam_from_board;
  for (double x : {0.0, b.width_mm()})
    for (double y : {0.0, b.height_mm()})
      if ((turntable_from_board * Eigen::Vector3d(x, y, 0)).z() < 5) return false;
  return true;
}

bool Acceptable(const VirtualRigModel& rig, const Rigid3d& pose, const BoardSpec& b, const HeldPoseOptions& o) {
  if (!AbovePlatter(rig, pose, b) || VisibleShare(rig.camera, pose, b) < o.min_visible) return false;
  return !o.in_projector ||
         VisibleShare(rig.projector.intrinsics, rig.camera_from_projector.inverse() * pose, b) >=
             o.min_projector_visible;
}

// Facing the camera (board z along the view, so the printed side is seen the right way
// round), turned in its plane and tilted about a line in its plane, centred at `centre`.
Rigid3d Facing(const Eigen::Vector3d& centre, double spin, double tilt, double tilt_axis, const BoardSpec& b) {
  Rigid3d p = Rigid3d::Identity();
  const Eigen::Vector3d axis(std::cos(tilt_axis), std::sin(tilt_axis), 0);
  p.linear() = (Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(tilt, axis)).toRotationMatrix();
  p.translation() = centre - p.linear() * Eigen::Vector3d(b.width_mm() / 2, b.height_mm() / 2, 0);
  return p;
}

}  // namespace

std::vector<Rigid3d> HeldBoardPoses(const VirtualRigModel& rig, const BoardSpec& b, const HeldPoseOptions& o) {
  b.Check();
  SHERD_CHECK_INPUT(o.count >= 1 && o.min_distance_mm > 0 && o.max_distance_mm >= o.min_distance_mm,
                    "held board poses: a count and a distance range");
  std::mt19937_64 rng(o.seed);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  std::vector<Rigid3d> poses;
  int tries = 0;  // for the pose being placed
  for (int attempt = 0; int(poses.size()) < o.count; ++attempt, ++tries) {
    SHERD_CHECK_INPUT(attempt < 200 * o.count, "held board poses: the rig leaves no room for a ", b.width_mm(), " x ",
                      b.height_mm(), " mm board in ", poses.size(), " of ", o.count, " poses");
    static const int order[9] = {4, 0, 8, 2, 6, 1, 7, 3, 5};  // the centre, then corners, then edges
    const int cell = order[poses.size() % 9];
    // Aimed at the cell, then, where the board does not fit there, nearer the centre.
    const double pull = std::max(0.2, 1.0 - tries / 60.0);
    const double fx = 0.5 + pull * ((cell % 3 + uniform(0.2, 0.8)) / 3 - 0.5);
    const double fy = 0.5 + pull * ((cell / 3 + uniform(0.2, 0.8)) / 3 - 0.5);
    Eigen::Vector3d ray;
    if (!rig.camera.Unproject(Eigen::Vector2d(fx * rig.camera.width, fy * rig.camera.height), &ray)) continue;
    const double distance = uniform(o.min_distance_mm, o.max_distance_mm);
    const bool square_on = poses.empty();
    const double tilt = square_on ? 0 : uniform(0.5 * o.max_tilt_deg, o.max_tilt_deg) * kDeg;
    const Rigid3d pose = Facing(ray / ray.z() * distance, uniform(-15, 15) * kDeg, tilt,
                                uniform(0, 2 * std::numbers::pi), b);
    if (!Acceptable(rig, pose, b, o)) continue;
    poses.push_back(pose);
    tries = 0;
  }
  return poses;
}

Rigid3d PlatterBoardPose(const BoardSpec& b) {
  // Face up: the board's z (into the card) points down, x along the turntable's x.
  Rigid3d p = Rigid3d::Identity();
  p.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  p.translation() = Eigen::Vector3d(-b.width_mm() / 2, b.height_mm() / 2, b.thickness_mm);
  return p;
}

}  // namespace sherd
