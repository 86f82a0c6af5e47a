# SPDX-License-Identifier: GPL-3.0-or-later
# Calibration: boards and their detection (OpenCV's aruco), the camera's, the projector's and
# the turntable's calibration from captures.
sherd_library(sherd_calib SOURCES board.cc intrinsics.cc projector.cc radiometry.cc turntable.cc rig_calibration.cc opencv_import.cc
  PUBLIC sherd_sl
  PRIVATE opencv_aruco opencv_calib3d opencv_imgproc TBB::tbb)
