# SPDX-License-Identifier: GPL-3.0-or-later
# Ground truth: fracture sets (meshes, scanner-like clouds, pieces scanned on the virtual
# rig) and the evaluation of an assembly against their truth.
sherd_library(sherd_synthetic SOURCES fracture.cc scan_pieces.cc viewpoint_scans.cc evaluate.cc puzzle.cc
  PUBLIC sherd_splicing sherd_sim
  PRIVATE TBB::tbb)
