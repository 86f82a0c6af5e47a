# SPDX-License-Identifier: GPL-3.0-or-later
# Views into one model: ICP, FPFH and global registration, the multiview pose graph,
# fusion, session reading, and the register / align workflows.
sherd_library(sherd_registration
  SOURCES icp.cc fpfh.cc global_registration.cc multiview.cc multiway.cc multiway_pairs.cc pose_graph.cc fusion.cc exposure.cc session.cc register.cc register_scans.cc align.cc
  PUBLIC sherd_meshing sherd_filters sherd_sl
  PRIVATE opencv_features2d TBB::tbb)
