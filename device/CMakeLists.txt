# SPDX-License-Identifier: GPL-3.0-or-later
# `sherd-scan`: capture, on-device processing, the session writer, the rig file.
sherd_library(sherd_device SOURCES board_steady.cc calibrate.cc capture.cc pattern_capture.cc rig.cc rig_config.cc scan.cc
  PUBLIC sherd_drivers sherd_filters
  PRIVATE toml11::toml11)
sherd_cold_code(sherd_device SOURCES rig_config.cc)
add_subdirectory(serve)
add_executable(sherd-scan main.cc)
target_link_libraries(sherd-scan PRIVATE sherd_device sherd_serve CLI11::CLI11 sherd_warnings)
target_compile_options(sherd-scan PRIVATE ${SHERD_COLD_OPTIMISATION})
install(TARGETS sherd-scan RUNTIME DESTINATION bin COMPONENT device)
