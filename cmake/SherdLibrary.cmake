# SPDX-License-Identifier: GPL-3.0-or-later
# sherd_library(NAME SOURCES ... [PUBLIC deps...] [PRIVATE deps...])
# One folder, one static library: its headers are included as "folder/file.h" from the
# source root, it parses the shared precompiled header, and it gets the warning set.
# Which project libraries it may name is fixed by docs/architecture.md and checked by the
# `layers` test (cmake/check_layers.cmake), so a link here cannot hide a cycle.
# COLD: command-line glue, compiled as sherd_cold_code() below says.
function(sherd_library name)
  cmake_parse_arguments(L "COLD" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(${name} ${L_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${L_PUBLIC} PRIVATE sherd_warnings ${L_PRIVATE})
  if(L_COLD)
    sherd_cold_code(${name})
  else()
    target_precompile_headers(${name} REUSE_FROM sherd_pch)
  endif()
endfunction()

# sherd_cold_code(TARGET [SOURCES files...])
# Command-line glue (argument parsing, messages, the rig file's TOML) runs once per command,
# but CLI11 and toml11 are header-only: their whole implementation, compiled at -O3 in
# every source that uses them, was a quarter of the build. Such code is compiled at -O1
# (not in Debug builds). A whole target's sources parse their own precompiled header then,
# the shared one's plus CLI11 (a header precompiled at -O3 does not serve an -O1 source).
set(SHERD_COLD_OPTIMISATION $<$<NOT:$<CONFIG:Debug>>:-O1>)
function(sherd_cold_code target)
  cmake_parse_arguments(C "" "" "SOURCES" ${ARGN})
  if(C_SOURCES)
    set_source_files_properties(${C_SOURCES} TARGET_DIRECTORY ${target} PROPERTIES
      COMPILE_OPTIONS "${SHERD_COLD_OPTIMISATION}" SKIP_PRECOMPILE_HEADERS ON)
    return()
  endif()
  target_compile_options(${target} PRIVATE ${SHERD_COLD_OPTIMISATION})
  target_precompile_headers(${target} PRIVATE ${SHERD_PRECOMPILED} <CLI/CLI.hpp>)
endfunction()
