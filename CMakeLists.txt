# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.25)
project(sherd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SHERD_WERROR "Treat compiler warnings as errors" OFF)
option(SHERD_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(SHERD_BUILD_TESTS "Build the test suite" ON)
option(SHERD_BUILD_BENCH "Build the benchmarks" OFF)
# Test programs whose every case is labelled `slow`: the sanitizer and arm64 runs leave
# those cases out, so their builds need not compile them.
option(SHERD_BUILD_SLOW_TESTS "Build the test programs whose every case is labelled slow" ON)
# The real data sets the tests and benches read (never copied into the tree): each folder
# has a README with what it is, its truth and its licence.
set(SHERD_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Where the real test data sets are")
option(SHERD_BUILD_HOST "Build the host tool (off for a device-only cross build)" ON)
option(SHERD_BUILD_DEVICE "Build the rig's program and its backends (off for a host-only build)" ON)
# The rig's real backends, each needing its own library (drivers/CMakeLists.txt); the virtual
# rig and V4L2 are always built with the device program.
option(SHERD_WITH_LIBCAMERA "Build the libcamera camera backend (libcamera 0.0.3)" ON)
option(SHERD_WITH_GPIO "Build the GPIO stepper turntable backend (libgpiod 1.6)" ON)
option(SHERD_WITH_KMS "Build the KMS projector backend (libdrm)" ON)
option(SHERD_WITH_DLPC350 "Build the DLPC350 projector backend (libusb-1.0)" ON)
option(SHERD_WITH_CGAL "Build the host's second mesher, CGAL's Poisson (sherd register --mesher cgal)" ON)

# Every target of the project gets the same warning set; third-party headers are
# included as SYSTEM so their warnings do not fail the build.
add_library(sherd_warnings INTERFACE)
target_compile_options(sherd_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
  -Woverloaded-virtual -Wimplicit-fallthrough)
if(SHERD_WERROR)
  target_compile_options(sherd_warnings INTERFACE -Werror)
endif()
# The third-party and standard headers most sources include, parsed once per library and
# once for all the tests (-DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON turns it off). Project
# headers stay out, so each source still names what it uses of the project.
set(SHERD_PRECOMPILED <algorithm> <cmath> <cstdint> <filesystem> <functional> <memory> <optional>
    <string> <vector> <Eigen/Core> <Eigen/Geometry> <nlohmann/json.hpp> <opencv2/core.hpp>)

if(SHERD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  # Line tables are all a sanitizer's report needs; full debug information made the build
  # a fifth slower.
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_compile_options(-gline-tables-only)
  else()
    add_compile_options(-g1)
  endif()
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d aruco)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(nanoflann REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
if(SHERD_BUILD_DEVICE)
  find_package(toml11 3 REQUIRED)  # rig configuration files: human-edited, commented, with line numbers in errors
  # sherd-scan serve. Debian builds cpp-httplib as a library with TLS and compression, and its
  # header must be read with the same options: pkg-config gives them.
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)
  add_library(httplib::httplib ALIAS PkgConfig::HTTPLIB)
endif()

# The Debian architecture of the packages and the programs: a cross build names the target's.
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(SHERD_DEB_ARCHITECTURE arm64)
else()
  execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE SHERD_DEB_ARCHITECTURE
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()

# Every library parses one precompiled header, built once (cmake/SherdLibrary.cmake).
add_library(sherd_pch OBJECT cmake/precompiled.cc)
target_link_libraries(sherd_pch PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core sherd_warnings)
target_include_directories(sherd_pch SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_precompile_headers(sherd_pch PRIVATE ${SHERD_PRECOMPILED})
include(cmake/SherdLibrary.cmake)

add_subdirectory(common)
if(SHERD_BUILD_DEVICE)
  add_subdirectory(drivers)
  add_subdirectory(device)
endif()
if(SHERD_BUILD_HOST)
  add_subdirectory(host)
endif()

if(SHERD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
  if(NOT CMAKE_CROSSCOMPILING)  # the parsers' unit cases run on the target; the fuzzers here
    add_subdirectory(fuzz)
  endif()
endif()
add_subdirectory(packaging)
if(SHERD_BUILD_BENCH AND SHERD_BUILD_DEVICE AND SHERD_BUILD_HOST)  # the benches scan on the virtual rig
  add_subdirectory(bench)
endif()
