// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The projector calibrated as an inverse camera (Moreno & Taubin, "Simple, accurate, and
// robust projector-camera calibration", 3DIMPVT 2012): the structured-light sequence on the
// board gives each camera pixel its projector column and row; a homography fitted to the
// pixels around a board corner carries the corner into the projector's image to sub-pixel
// (a local homography: the board is planar there, and the lens's distortion is smooth over
// a few squares). The projector's corners then calibrate it as the camera's calibrate the
// camera, and the pairs of corners give camera_from_projector (cv::stereoCalibrate).

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/calib/intrinsics.h"

namespace sherd {

struct ProjectorCornerOptions {
  double window_squares = 0.45;  // half-width of the window about each corner, in squares
  int min_pixels = 40;           // decoded pixels a window needs
  double max_rms_px = 0.5;       // a window fitting worse than this (an edge, a misdecode) is dropped
  void Check() const;
};

// Board corners in projector pixels; `u`, `v` are CV_32F projector columns and rows per
// camera pixel (NaN where not decoded). Corners whose window is too empty are left out.
BoardDetection ProjectorCorners(const BoardSpec& board, const BoardDetection& camera, const cv::Mat& u,
                                const cv::Mat& v, const ProjectorCornerOptions& options = {});

struct ProjectorCalibrationResult {
  IntrinsicsResult intrinsics;  // the projector's, from its corners alone
  Rigid3d camera_from_projector = Rigid3d::Identity();
  double stereo_rms_px = 0;     // over the camera's and the projector's corners together
  int views = 0;
};

// `camera_views` and `projector_views` pair by name. Throws InputError as CalibrateIntrinsics.
ProjectorCalibrationResult CalibrateProjector(const BoardSpec& board, const std::vector<BoardView>& camera_views,
                                              const std::vector<BoardView>& projector_views,
                                              const PinholeCamera& camera, int width, int height,
                                              const IntrinsicsOptions& options);

}  // namespace sherd
