# SPDX-License-Identifier: GPL-3.0-or-later
# Point-cloud filters: denoising (statistical, radius, components, paper 000's k-means) and
# Otsu edge points.
sherd_library(sherd_filters SOURCES denoise.cc kmeans_denoise.cc denoise_pipeline.cc edge_points.cc
  PUBLIC sherd_geometry opencv_core
  PRIVATE opencv_imgproc TBB::tbb)
target_include_directories(sherd_filters SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
