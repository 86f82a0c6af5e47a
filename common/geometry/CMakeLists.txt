# SPDX-License-Identifier: GPL-3.0-or-later
# Clouds and meshes, rigid transforms, nearest neighbours (nanoflann), the cell grid and
# sampling on it.
sherd_library(sherd_geometry SOURCES geometry.cc transform.cc knn.cc cell_grid.cc
  PUBLIC sherd_base Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE TBB::tbb nanoflann::nanoflann)
