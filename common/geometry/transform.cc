// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/geometry/transform.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <vector>

#include "common/base/error.h"

namespace sherd {

void TransformCloud(PointCloud* c, const Rigid3d& t) {
  for (auto& p : c->positions) p = (t * p.cast<double>()).cast<float>();
  for (auto& n : c->normals) n = (t.linear() * n.cast<double>()).cast<float>();
}

Rigid3d RotZ(double angle) {
  Rigid3d t = Rigid3d::Identity();
  t.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

namespace {

// The polar factor U V^T of R = U S V^T: the rotation nearest R in the Frobenius norm
// (R's determinant is positive, so no reflection needs undoing).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& r) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * svd.matrixV().transpose();
}

}  // namespace

Rigid3d RigidFromRowMajor(const std::array<double, 16>& m, const std::string& what) {
  for (double v : m) SHERD_CHECK_INPUT(std::isfinite(v), what, ": transform holds a non-finite number");
  SHERD_CHECK_INPUT(m[12] == 0 && m[13] == 0 && m[14] == 0 && m[15] == 1, what,
                    ": last row of the 4x4 transform must be 0 0 0 1");
  Eigen::Matrix3d r;
  r << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  // Other tools write rotations in float, or to 6-9 digits: orthogonal to 1e-7-1e-5 only. Up
  // to 1e-3 (a shear of 0.06 degrees) the matrix is taken as the rotation nearest it; beyond,
  // it is not rigid (a scale, a shear, a reflection) and is refused with the figure.
  const double ortho = (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  SHERD_CHECK_INPUT(ortho < 1e-3 && r.determinant() > 0, what,
                    ": rotation part is not a proper rotation (|R R^T - I| = ", ortho, ", at most 1e-3 is taken)");
  Rigid3d t = Rigid3d::Identity();
  t.linear() = ortho > 1e-12 ? NearestRotation(r) : r;  // what Sherd writes is kept to the bit
  t.translation() = Eigen::Vector3d(m[3], m[7], m[11]);
  return t;
}

std::array<double, 16> RowMajor(const Rigid3d& t) {
  std::array<double, 16> m{};
  const Eigen::Matrix4d a = t.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[r * 4 + c] = a(r, c);
  return m;
}

Vector6d LogRigid(const Rigid3d& t) {
  const Eigen::AngleAxisd aa(t.rotation());
  Vector6d xi;
  xi.head<3>() = aa.angle() * aa.axis();
  xi.tail<3>() = t.translation();
  return xi;
}

Rigid3d ExpRigid(const Vector6d& xi) {
  Rigid3d t = Rigid3d::Identity();
  const double angle = xi.head<3>().norm();
  if (angle > 0) t.linear() = Eigen::AngleAxisd(angle, xi.head<3>() / angle).toRotationMatrix();
  t.translation() = xi.tail<3>();
  return t;
}

double RotationAngle(const Rigid3d& t) {
  const double c = (t.linear().trace() - 1.0) / 2.0;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

bool SamePose(const Rigid3d& a, const Rigid3d& b, const Eigen::Vector3d& about, double max_angle,
              double max_distance_mm) {
  return RotationAngle(a.inverse() * b) <= max_angle && (a * about - b * about).norm() <= max_distance_mm;
}

Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
               const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();  // right, for y pointing down
  const Eigen::Vector3d y = z.cross(x);
  Rigid3d world_from_camera = Rigid3d::Identity();
  world_from_camera.linear().col(0) = x;
  world_from_camera.linear().col(1) = y;
  world_from_camera.linear().col(2) = z;
  world_from_camera.translation() = eye;
  return world_from_camera;
}

Rigid3d FitRigid(const std::vector<Eigen::Vector3f>& from, const std::vector<Eigen::Vector3f>& to) {
  SHERD_CHECK_INPUT(from.size() == to.size() && from.size() >= 3, "rigid fit: needs 3 or more point pairs, not ",
                    from.size(), " and ", to.size());
  Eigen::Matrix3Xd a(3, from.size()), b(3, to.size());
  for (std::size_t i = 0; i < from.size(); ++i)
    a.col(Eigen::Index(i)) = from[i].cast<double>(), b.col(Eigen::Index(i)) = to[i].cast<double>();
  Rigid3d t = Rigid3d::Identity();
  t.matrix() = Eigen::umeyama(a, b, false);
  return t;
}

using nlohmann::json;

Rigid3d TransformFromJson(const json& j, const std::string& where) {
  std::vector<double> v;
  try {
    v = j.get<std::vector<double>>();
  } catch (const json::exception&) {
    throw InputError(Cat(where, ": a transform must be an array of 16 numbers"));
  }
  SHERD_CHECK_INPUT(v.size() == 16, where, ": a transform must have 16 numbers, not ", v.size());
  std::array<double, 16> a{};
  std::copy(v.begin(), v.end(), a.begin());
  return RigidFromRowMajor(a, where);
}

json TransformToJson(const Rigid3d& t) {
  const auto m = RowMajor(t);
  return json(std::vector<double>(m.begin(), m.end()));
}

}  // namespace sherd
