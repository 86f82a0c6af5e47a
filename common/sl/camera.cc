// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/sl/camera.h"

#include <Eigen/Dense>
#include <cmath>

#include "common/base/error.h"

namespace sherd {
namespace {

// All 12 coefficients, zero-padded.
struct Coeffs {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0, k4 = 0, k5 = 0, k6 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  explicit Coeffs(const std::vector<double>& d) {
    double* dst[] = {&k1, &k2, &p1, &p2, &k3, &k4, &k5, &k6, &s1, &s2, &s3, &s4};
    for (std::size_t i = 0; i < d.size() && i < 12; ++i) *dst[i] = d[i];
  }
};

// OpenCV's model (see cv::projectPoints), and its 2x2 Jacobian for Gauss-Newton.
Eigen::Vector2d DistortWithJacobian(const Coeffs& c, const Eigen::Vector2d& p, Eigen::Matrix2d* J) {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double num = 1 + c.k1 * r2 + c.k2 * r4 + c.k3 * r6;
  const double den = 1 + c.k4 * r2 + c.k5 * r4 + c.k6 * r6;
  const double radial = num / den;
  const double a1 = 2 * x * y, a2 = r2 + 2 * x * x, a3 = r2 + 2 * y * y;
  Eigen::Vector2d d(x * radial + c.p1 * a1 + c.p2 * a2 + c.s1 * r2 + c.s2 * r4,
                    y * radial + c.p1 * a3 + c.p2 * a1 + c.s3 * r2 + c.s4 * r4);
  if (J) {
    const double dnum = c.k1 + 2 * c.k2 * r2 + 3 * c.k3 * r4;  // d num / d r2
    const double dden = c.k4 + 2 * c.k5 * r2 + 3 * c.k6 * r4;
    const double drad = (dnum * den - num * dden) / (den * den);
    const double dr2x = 2 * x, dr2y = 2 * y;
    (*J)(0, 0) = radial + x * drad * dr2x + c.p1 * 2 * y + c.p2 * (dr2x + 4 * x) + (c.s1 + 2 * c.s2 * r2) * dr2x;
    (*J)(0, 1) = x * drad * dr2y + c.p1 * 2 * x + c.p2 * dr2y + (c.s1 + 2 * c.s2 * r2) * dr2y;
    (*J)(1, 0) = y * drad * dr2x + c.p1 * dr2x + c.p2 * 2 * y + (c.s3 + 2 * c.s4 * r2) * dr2x;
    (*J)(1, 1) = radial + y * drad * dr2y + c.p1 * (dr2y + 4 * y) + c.p2 * 2 * x + (c.s3 + 2 * c.s4 * r2) * dr2y;
  }
  return d;
}

}  // namespace

void PinholeCamera::Check() const {
  SHERD_CHECK_INPUT(width > 0 && height > 0, "camera size ", width, "x", height, " is not positive");
  SHERD_CHECK_INPUT(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0,
                    "focal lengths fx=", fx, " fy=", fy, " must be positive");
  SHERD_CHECK_INPUT(std::isfinite(cx) && std::isfinite(cy), "principal point is not finite");
  const std::size_t n = distortion.size();
  SHERD_CHECK_INPUT(n == 0 || n == 4 || n == 5 || n == 8 || n == 12, "distortion has ", n,
                    " coefficients; OpenCV's model takes 4, 5, 8 or 12 (14, with tilt, is not supported)");
  for (double d : distortion) SHERD_CHECK_INPUT(std::isfinite(d), "distortion coefficient is not finite");
}

bool PinholeCamera::HasDistortion() const {
  for (double d : distortion)
    if (d != 0) return true;
  return false;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector2d PinholeCamera::Distort(const Eigen::Vector2d& xy) const {
  if (!HasDistortion()) return xy;
  return DistortWithJacobian(Coeffs(distortion), xy, nullptr);
}

Eigen::Matrix2d PinholeCamera::DistortJacobian(const Eigen::Vector2d& xy) const {
  if (!HasDistortion()) return Eigen::Matrix2d::Identity();
  Eigen::Matrix2d J;
  DistortWithJacobian(Coeffs(distortion), xy, &J);
  return J;
}

bool PinholeCamera::Undistort(const Eigen::Vector2d& distorted, Eigen::Vector2d* xy) const {
  if (!HasDistortion()) {
    *xy = distorted;
    return true;
  }
  const Coeffs c(distortion);
  // Start from one fixed-point step of the radial part: Newton then needs a step fewer.
  const double r2 = distorted.squaredNorm();
  const double radial = 1 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  return UndistortFrom(distorted, radial > 0.2 ? Eigen::Vector2d(distorted / radial) : distorted, xy);
}

bool PinholeCamera::UndistortFrom(const Eigen::Vector2d& distorted, const Eigen::Vector2d& start,
                                  Eigen::Vector2d* xy) const {
  if (!HasDistortion()) {
    *xy = distorted;
    return true;
  }
  const Coeffs c(distortion);
  Eigen::Vector2d p = start;
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d r = DistortWithJacobian(c, p, &J) - distorted;
    if (r.squaredNorm() < 1e-30) break;
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return false;
    p -= J.inverse() * r;
    if (!p.allFinite()) return false;
  }
  *xy = p;
  return (DistortWithJacobian(c, p, nullptr) - distorted).norm() < 1e-10;
}

bool PinholeCamera::Project(const Eigen::Vector3d& pc, Eigen::Vector2d* pixel) const {
  if (!(pc.z() > 0)) return false;
  const Eigen::Vector2d d = Distort(Eigen::Vector2d(pc.x() / pc.z(), pc.y() / pc.z()));
  *pixel = Eigen::Vector2d(fx * d.x() + cx, fy * d.y() + cy);
  return true;
}

bool PinholeCamera::Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const {
  Eigen::Vector2d xy;
  if (!Undistort(Eigen::Vector2d((pixel.x() - cx) / fx, (pixel.y() - cy) / fy), &xy)) return false;
  *ray = Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
  return true;
}

bool PinholeCamera::UndistortPixel(const Eigen::Vector2d& pixel, Eigen::Vector2d* out) const {
  Eigen::Vector2d xy;
  if (!Undistort(Eigen::Vector2d((pixel.x() - cx) / fx, (pixel.y() - cy) / fy), &xy)) return false;
  *out = Eigen::Vector2d(fx * xy.x() + cx, fy * xy.y() + cy);
  return true;
}

}  // namespace sherd
