# SPDX-License-Identifier: GPL-3.0-or-later
# File formats: PLY, OBJ, images, the scan session (session.json), transform files.
sherd_library(sherd_io SOURCES ply.cc obj.cc image_io.cc session_file.cc transform_file.cc
  PUBLIC sherd_geometry opencv_core
  PRIVATE opencv_imgcodecs TBB::tbb)
target_include_directories(sherd_io SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
