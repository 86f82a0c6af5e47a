# SPDX-License-Identifier: GPL-3.0-or-later
add_library(sherd_device capture.cc pattern_capture.cc rig.cc rig_config.cc scan.cc)
target_link_libraries(sherd_device PUBLIC sherd_drivers PRIVATE sherd_warnings toml11::toml11)
target_precompile_headers(sherd_device PRIVATE ${SHERD_PRECOMPILED})
add_executable(sherd-scan main.cc)
target_link_libraries(sherd-scan PRIVATE sherd_device CLI11::CLI11 sherd_warnings)
install(TARGETS sherd-scan RUNTIME DESTINATION bin COMPONENT device)
