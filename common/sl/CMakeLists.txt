# SPDX-License-Identifier: GPL-3.0-or-later
# Structured light: pattern sequences, decoding, the camera model, calibration,
# triangulation, and a raw capture turned into a view.
sherd_library(sherd_sl SOURCES patterns.cc decode.cc triangulate.cc point_rows.cc camera.cc calibration.cc view_pipeline.cc
  sequence.cc sequence_plan.cc sequence_decode.cc sequence_edges.cc sequence_noise.cc projected_sequence.cc
  PUBLIC sherd_io
  PRIVATE TBB::tbb opencv_imgproc)
# The decoder's and triangulator's per-pixel loops vectorise only if sqrt need not set errno and a select may
# evaluate both sides; nothing in them reads errno or traps on floating-point exceptions.
# A precompiled header must be built with the same math options, so these files parse their own.
set_source_files_properties(decode.cc point_rows.cc PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math"
                            SKIP_PRECOMPILE_HEADERS ON)
