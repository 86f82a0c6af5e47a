// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/calib/turntable.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "common/base/error.h"

namespace sherd {
namespace {

constexpr double kRadToDeg = 180 / std::numbers::pi;

double Wrap(double a) { return std::remainder(a, 2 * std::numbers::pi); }

Rigid3d BoardPose(const BoardSpec& b, const BoardDetection& d, const PinholeCamera& cam) {
  cv::Mat K, rvec, tvec;
  cv::eigen2cv(cam.K(), K);
  cv::solvePnP(BoardPoints(b, d.ids), d.pixels, K, cam.distortion, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE);
  return RigidFromRvecTvec(rvec, tvec);
}

// The unit direction every relative rotation M_k = R_k R_0^T leaves fixed: the eigenvector
// of sum (M_k - I)^T (M_k - I) with the smallest eigenvalue. Pointing up: against the
// board's z, which points into the platter.
Eigen::Vector3d AxisDirection(const std::vector<Rigid3d>& poses) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  for (std::size_t k = 1; k < poses.size(); ++k) {
    const Eigen::Matrix3d D = poses[k].linear() * poses[0].linear().transpose() - Eigen::Matrix3d::Identity();
    A += D.transpose() * D;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
  Eigen::Vector3d a = es.eigenvectors().col(0);
  if (a.dot(poses[0].linear().col(2)) > 0) a = -a;
  return a;
}

// A point of the axis: the common centre of the circles the board's corners run on, in the
// plane across the axis. Each corner j at view k projects to p_kj; |p_kj - c|^2 = r_j^2 is
// linear in c and e_j = r_j^2 - |c|^2 (2 p.c + e_j = |p|^2), solved in least squares over
// every corner seen. The points are the boards' corners where each view's pose puts them:
// a pose's rotation error moves them by its angle times the board's size, not times the
// camera's distance, as a centre from the relative rotations would.
Eigen::Vector3d AxisPoint(const BoardSpec& b, const std::vector<Rigid3d>& poses, const Eigen::Vector3d& a) {
  Eigen::Vector3d u = a.unitOrthogonal(), w = a.cross(u);
  const int corners = b.CornerCount(), n = int(poses.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n * corners, 2 + corners);
  Eigen::VectorXd rhs(n * corners);
  double height = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < corners; ++j) {
      const Eigen::Vector3d x = poses[std::size_t(k)] * b.Corner(j);
      const Eigen::Vector2d p(x.dot(u), x.dot(w));
      const int row = k * corners + j;
      A(row, 0) = 2 * p.x();
      A(row, 1) = 2 * p.y();
      A(row, 2 + j) = 1;
      rhs(row) = p.squaredNorm();
      height += x.dot(a);
    }
  const Eigen::VectorXd sol = A.colPivHouseholderQr().solve(rhs);
  // Along the axis: the corners' mean height, which the caller moves to the platter.
  return sol(0) * u + sol(1) * w + a * (height / double(n * corners));
}

// The signed angle of M_k about a.
double AngleAbout(const Eigen::Matrix3d& M, const Eigen::Vector3d& a) {
  const Eigen::AngleAxisd aa(M);
  return aa.angle() * (aa.axis().dot(a) >= 0 ? 1 : -1);
}

// Platter angle per commanded angle, from the first step alone: the capture makes it small
// (15 degrees), so that even a motor turning twice as far or backwards is not folded.
double TurnRatio(const std::vector<Rigid3d>& poses, const std::vector<double>& commanded, const Eigen::Vector3d& a) {
  const double asked = Wrap(commanded[1] - commanded[0]);
  SHERD_CHECK_INPUT(std::abs(asked) > 1e-6, "turntable calibration: the first two views were taken at one commanded angle");
  SHERD_CHECK_INPUT(std::abs(asked) <= 60 / kRadToDeg, "turntable calibration: the first two usable views are ",
                    asked * kRadToDeg, " degrees apart; a motor off by a factor of 2 could not be told (at most 60)");
  const double turned = AngleAbout(poses[1].linear() * poses[0].linear().transpose(), a);
  SHERD_CHECK_INPUT(std::abs(turned) > 1e-3, "turntable calibration: the board did not turn (", turned * kRadToDeg,
                    " degrees for ", asked * kRadToDeg, " commanded): is the motor driven?");
  return turned / asked;
}

// Each view's angle from the first, the turn that the ratio predicts choosing the whole turns;
// then the ratio refitted over them all.
std::vector<double> Unwrapped(const std::vector<Rigid3d>& poses, const std::vector<double>& commanded,
                              const Eigen::Vector3d& a, double& ratio) {
  std::vector<double> angles{0.0};
  double num = 0, den = 0;
  for (std::size_t k = 1; k < poses.size(); ++k) {
    const double measured = AngleAbout(poses[k].linear() * poses[0].linear().transpose(), a);
    const double asked = commanded[k] - commanded[0], predicted = ratio * asked;
    angles.push_back(measured + 2 * std::numbers::pi * std::round((predicted - measured) / (2 * std::numbers::pi)));
    num += angles.back() * asked;
    den += asked * asked;
  }
  ratio = num / den;
  return angles;
}

double CircleRms(const BoardSpec& b, const std::vector<Rigid3d>& poses, const Eigen::Vector3d& a,
                 const Eigen::Vector3d& c, const std::vector<double>& angles) {
  double sq = 0;
  long n = 0;
  for (std::size_t k = 1; k < poses.size(); ++k) {
    const Eigen::Matrix3d M = Eigen::AngleAxisd(angles[k], a).toRotationMatrix();
    for (int id = 0; id < b.CornerCount(); ++id) {
      const Eigen::Vector3d x0 = poses[0] * b.Corner(id), xk = poses[k] * b.Corner(id);
      sq += (xk - (c + M * (x0 - c))).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sq / double(std::max(1L, n)));
}

}  // namespace

TurntableCalibrationResult CalibrateTurntable(const BoardSpec& b, const std::vector<PlatterView>& views,
                                              const PinholeCamera& cam, const Rigid3d& design) {
  TurntableCalibrationResult out;
  std::vector<Rigid3d> poses;
  std::vector<double> commanded;
  for (const auto& v : views) {
    if (!v.detection.ok()) {
      out.refused.push_back({v.name, v.detection.problem});
      continue;
    }
    poses.push_back(BoardPose(b, v.detection, cam));
    commanded.push_back(v.commanded_rad);
    out.used.push_back(v.name);
  }
  SHERD_CHECK_INPUT(poses.size() >= 3, "turntable calibration: the board on the platter was seen in ", poses.size(),
                    " of ", views.size(), " views; at least 3 are needed (is the board on the platter, in view?)");
  const Eigen::Vector3d a = AxisDirection(poses);
  out.turn_ratio = TurnRatio(poses, commanded, a);
  const std::vector<double> angles = Unwrapped(poses, commanded, a, out.turn_ratio);
  const Eigen::Vector3d c = AxisPoint(b, poses, a);
  out.circle_rms_mm = CircleRms(b, poses, a, c, angles);
  for (double x : angles) out.measured_deg.push_back(x * kRadToDeg);
  // The platter's surface: where the axis meets the printed face, less the board's thickness.
  const Eigen::Vector3d n = poses[0].linear().col(2), face = poses[0].translation();
  const Eigen::Vector3d on_face = c + a * (n.dot(face - c) / n.dot(a));
  Eigen::Vector3d x = design.linear().col(0) - a * a.dot(design.linear().col(0));
  SHERD_CHECK_INPUT(x.norm() > 1e-3, "turntable calibration: the axis lies along the design's x axis");
  x.normalize();
  out.camera_from_turntable = Rigid3d::Identity();
  out.camera_from_turntable.linear() << x, a.cross(x), a;
  out.camera_from_turntable.translation() = on_face - a * b.thickness_mm;
  return out;
}

}  // namespace sherd
