# SPDX-License-Identifier: GPL-3.0-or-later
# sherd_library(NAME SOURCES ... [PUBLIC deps...] [PRIVATE deps...])
# One folder, one static library: its headers are included as "folder/file.h" from the
# source root, it parses the shared precompiled header, and it gets the warning set.
# Which project libraries it may name is fixed by docs/architecture.md and checked by the
# `layers` test (cmake/check_layers.cmake), so a link here cannot hide a cycle.
function(sherd_library name)
  cmake_parse_arguments(L "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(${name} ${L_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${L_PUBLIC} PRIVATE sherd_warnings ${L_PRIVATE})
  target_precompile_headers(${name} REUSE_FROM sherd_pch)
endfunction()
