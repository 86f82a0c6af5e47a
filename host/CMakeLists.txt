# SPDX-License-Identifier: GPL-3.0-or-later
add_library(sherd_host align.cc decode.cc fusion.cc global_registration.cc info.cc multiview.cc pose_graph.cc register.cc session.cc)
target_link_libraries(sherd_host PUBLIC sherd_common PRIVATE sherd_warnings TBB::tbb)
add_executable(sherd main.cc)
target_link_libraries(sherd PRIVATE sherd_host CLI11::CLI11 sherd_warnings)
install(TARGETS sherd RUNTIME DESTINATION bin)
