# SPDX-License-Identifier: GPL-3.0-or-later
# cmake -DSCRIPT=<demo.sh> -DBINARY_DIR=<a release build> -P check_demo.cmake
# Fails when a program path the demo script sets (scan=..., sherd=..., under ./build/release/)
# is not where this build puts the program: the README's main command would stop there.
cmake_minimum_required(VERSION 3.25)
file(STRINGS "${SCRIPT}" lines REGEX "^(scan|sherd)=")
list(LENGTH lines n)
if(NOT n EQUAL 2)
  message(FATAL_ERROR "${SCRIPT}: expected the lines scan=... and sherd=..., found ${n}")
endif()
foreach(line IN LISTS lines)
  string(REGEX REPLACE "^[a-z]+=\\./build/release/" "" rel "${line}")
  if(NOT EXISTS "${BINARY_DIR}/${rel}")
    message(FATAL_ERROR "${SCRIPT}: '${line}': no ${BINARY_DIR}/${rel}")
  endif()
  message(STATUS "${rel}: found")
endforeach()
