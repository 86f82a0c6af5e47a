# SPDX-License-Identifier: GPL-3.0-or-later
# `sherd`: one file per subcommand, listed in one table (commands.cc).
sherd_library(sherd_cli SOURCES commands.cc info.cc calibrate.cc decode.cc align.cc denoise.cc register.cc fracture.cc puzzle.cc splice.cc evaluate.cc draw.cc
  PUBLIC sherd_synthetic sherd_drawing CLI11::CLI11 COLD)
add_executable(sherd main.cc)
target_link_libraries(sherd PRIVATE sherd_cli sherd_warnings)
target_compile_options(sherd PRIVATE ${SHERD_COLD_OPTIMISATION})
target_precompile_headers(sherd REUSE_FROM sherd_cli)
install(TARGETS sherd RUNTIME DESTINATION bin COMPONENT host)
