# SPDX-License-Identifier: GPL-3.0-or-later
# Benchmarks: speed and accuracy side by side with peers, printed as ratios. Not tests.
add_executable(render_bench render_bench.cc)
target_link_libraries(render_bench PRIVATE sherd_common sherd_warnings)
add_executable(ply_bench ply_bench.cc)
target_link_libraries(ply_bench PRIVATE sherd_common sherd_warnings)
find_package(OpenCV 4.6 REQUIRED COMPONENTS structured_light)
add_executable(decode_bench decode_bench.cc)
target_link_libraries(decode_bench PRIVATE sherd_device opencv_structured_light TBB::tbb sherd_warnings)
add_executable(denoise_bench denoise_bench.cc)
target_link_libraries(denoise_bench PRIVATE sherd_device TBB::tbb sherd_warnings)
target_compile_definitions(denoise_bench PRIVATE SHERD_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# PCL is a peer to compare with, never a dependency of Sherd itself.
# PCL's registration pulls in VTK as an optional dependency, whose Debian config needs MPI;
# none of it is needed here, so VTK is not looked for.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
find_package(PCL 1.13 QUIET COMPONENTS common filters kdtree search registration)
if(PCL_FOUND)
  target_compile_definitions(denoise_bench PRIVATE SHERD_HAVE_PCL)
  target_include_directories(denoise_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(denoise_bench PRIVATE ${PCL_LIBRARIES})
endif()
add_executable(scan_bench scan_bench.cc)
target_link_libraries(scan_bench PRIVATE sherd_device TBB::tbb sherd_warnings)
add_executable(register_bench register_bench.cc)
target_link_libraries(register_bench PRIVATE sherd_host sherd_device TBB::tbb sherd_warnings)
target_compile_definitions(register_bench PRIVATE SHERD_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
if(PCL_FOUND)
  target_compile_definitions(register_bench PRIVATE SHERD_HAVE_PCL)
  target_include_directories(register_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(register_bench PRIVATE ${PCL_LIBRARIES})
  # GCC 12 sees out-of-bounds SSE loads in PCL's own inlined templates.
  target_compile_options(register_bench PRIVATE -Wno-array-bounds)
endif()
