// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Pinhole camera with OpenCV's distortion model (docs/formats.md): coefficients in OpenCV's
// order k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4]]], so calibrations from
// cv::calibrateCamera drop in unchanged. A projector is the same model run backwards.

#include <Eigen/Core>
#include <vector>

namespace sherd {

struct PinholeCamera {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<double> distortion;  // 0, 4, 5, 8 or 12 coefficients

  // Throws InputError if the size, focal lengths or coefficient count are invalid.
  void Check() const;
  bool HasDistortion() const;
  Eigen::Matrix3d K() const;

  // Normalised undistorted image coordinates (x/z, y/z) -> distorted normalised.
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy) const;
  // d Distort / d xy at xy.
  Eigen::Matrix2d DistortJacobian(const Eigen::Vector2d& xy) const;
  // Inverse of Distort by Gauss-Newton on the full model: converges to ~1e-14 where
  // OpenCV's fixed-point undistortPoints stops at its iteration count. Returns false if
  // it did not converge (far outside the calibrated field).
  bool Undistort(const Eigen::Vector2d& distorted, Eigen::Vector2d* xy) const;
  // The same from a start near the answer (a neighbouring pixel's): fewer steps.
  bool UndistortFrom(const Eigen::Vector2d& distorted, const Eigen::Vector2d& start, Eigen::Vector2d* xy) const;

  // Camera-frame point -> pixel. Returns false for points at or behind z = 0.
  bool Project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const;
  // Pixel -> unit ray direction in the camera frame (z > 0). Pixel centres are at
  // integer coordinates, as in OpenCV.
  bool Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const;
  // Pixel -> undistorted pixel with the same K.
  bool UndistortPixel(const Eigen::Vector2d& pixel, Eigen::Vector2d* undistorted) const;
  bool InImage(const Eigen::Vector2d& pixel) const {
    return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < width - 0.5 && pixel.y() < height - 0.5;
  }
};

}  // namespace sherd
