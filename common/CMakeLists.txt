# SPDX-License-Identifier: GPL-3.0-or-later
add_library(sherd_common
  builtin_objects.cc calibration.cc camera.cc cell_grid.cc decode.cc denoise.cc denoise_pipeline.cc edge_points.cc file_util.cc geometry.cc icp.cc image_io.cc kmeans_denoise.cc knn.cc mesh_distance.cc obj.cc patterns.cc progress.cc triangulate.cc view_pipeline.cc
  object_scene.cc ply.cc render.cc scene.cc transform.cc)
target_include_directories(sherd_common PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(sherd_common SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(sherd_common
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  PRIVATE sherd_warnings embree TBB::tbb nanoflann::nanoflann)
# The decoder's per-pixel loops vectorise only if sqrt need not set errno and a select may
# evaluate both sides; nothing in it reads errno or traps on floating-point exceptions.
# A precompiled header must be built with the same math options, so this file parses its own.
set_source_files_properties(decode.cc PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math"
                            SKIP_PRECOMPILE_HEADERS ON)
target_precompile_headers(sherd_common PRIVATE ${SHERD_PRECOMPILED})
