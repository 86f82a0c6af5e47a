# SPDX-License-Identifier: GPL-3.0-or-later
# Reassembly: fragment analysis (fracture faces, rims), break edges, point pair features,
# pairwise matching, the global assembly, open breaks between groups, and the report.
sherd_library(sherd_splicing
  SOURCES fragment_analysis.cc thin_shell.cc break_edges.cc contour.cc contour_match.cc ppf.cc splice_match.cc assembly.cc open_breaks.cc gluing.cc splice.cc splice_report.cc
  PUBLIC sherd_registration
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_features2d TBB::tbb)
