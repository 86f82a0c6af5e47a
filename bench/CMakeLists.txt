# SPDX-License-Identifier: GPL-3.0-or-later
# Benchmarks: speed and accuracy side by side with peers, printed as ratios. Not tests.
add_executable(render_bench render_bench.cc)
target_link_libraries(render_bench PRIVATE sherd_common sherd_warnings)
add_executable(ply_bench ply_bench.cc)
target_link_libraries(ply_bench PRIVATE sherd_common sherd_warnings)
find_package(OpenCV 4.6 REQUIRED COMPONENTS structured_light)
add_executable(decode_bench decode_bench.cc)
target_link_libraries(decode_bench PRIVATE sherd_device opencv_structured_light TBB::tbb sherd_warnings)
