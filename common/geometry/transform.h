// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Rigid transforms. A transform is named target_from_source and composes right to left:
// camera_from_object = camera_from_turntable * turntable_from_object.

#include <Eigen/Geometry>
#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"

namespace sherd {

using Rigid3d = Eigen::Isometry3d;

// Rotation about +z by `angle` radians (a turntable at platter angle `angle`).
Rigid3d RotZ(double angle);

// Moves a cloud's positions and turns its normals.
void TransformCloud(PointCloud* cloud, const Rigid3d& t);

// Rotation and translation from a row-major 4x4 (docs/frames.md's 16-number JSON form).
// Throws InputError naming `what` if the last row is not 0 0 0 1 or the rotation is not
// orthonormal with determinant +1 to within 1e-3 (|R R^T - I|); a rotation orthogonal only
// to within that (written in float or to a few digits) becomes the rotation nearest it.
Rigid3d RigidFromRowMajor(const std::array<double, 16>& m, const std::string& what);
std::array<double, 16> RowMajor(const Rigid3d& t);

// A rigid transform as docs/frames.md's JSON: 16 numbers, row-major.
nlohmann::json TransformToJson(const Rigid3d& t);
// The inverse; throws InputError naming `where` if it is not 16 numbers or not rigid.
Rigid3d TransformFromJson(const nlohmann::json& j, const std::string& where);

// A small motion as 6 numbers: rotation vector (radians) then translation (mm), taken
// apart (not the SE(3) exponential): Exp applies the rotation about the origin, then the
// translation. ICP's updates and the pose graph's residuals use this one parameterisation.
using Vector6d = Eigen::Matrix<double, 6, 1>;
Vector6d LogRigid(const Rigid3d& t);
Rigid3d ExpRigid(const Vector6d& xi);

// The rigid motion that best maps `from` onto `to` in the least-squares sense (Umeyama
// 1991, no scale); needs at least 3 points, not all on one line.
Rigid3d FitRigid(const std::vector<Eigen::Vector3f>& from, const std::vector<Eigen::Vector3f>& to);

// Angle of the rotation part in radians, in [0, pi].
double RotationAngle(const Rigid3d& t);

// Whether two poses of one object agree: they turn it within `max_angle` radians of each
// other and put the point `about` (in the object's frame) within `max_distance_mm`.
bool SamePose(const Rigid3d& a, const Rigid3d& b, const Eigen::Vector3d& about, double max_angle,
              double max_distance_mm);

// world_from_camera for an OpenCV camera (x right, y down, z forward) at `eye` looking at
// `target`, with the image's "up" (-y) as close to world `up` as possible.
Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
               const Eigen::Vector3d& up);

}  // namespace sherd
