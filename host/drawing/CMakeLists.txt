# SPDX-License-Identifier: GPL-3.0-or-later
# Drawings for publication: feature lines in orthographic views with hidden lines removed,
# vessel profiles from the rotation axis, written as SVG, PDF and PNG through Cairo.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
sherd_library(sherd_drawing
  SOURCES feature_lines.cc link_points.cc profile.cc profile_measure.cc views.cc drawing.cc draw.cc profile_panel.cc completion.cc completion_report.cc
  PUBLIC sherd_splicing
  PRIVATE PkgConfig::CAIRO opencv_imgproc TBB::tbb)
