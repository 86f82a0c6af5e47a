# SPDX-License-Identifier: GPL-3.0-or-later
# Cross build for the rig's arm64 board with Debian's g++-aarch64-linux-gnu, against an arm64
# sysroot (scripts/arm64-sysroot.sh; set SHERD_SYSROOT, as a cache variable or in the
# environment) or, without one, Debian's multiarch -dev:arm64 packages on this machine.
# Tests run through qemu-user.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

if(NOT SHERD_SYSROOT AND DEFINED ENV{SHERD_SYSROOT})
  set(SHERD_SYSROOT "$ENV{SHERD_SYSROOT}")
endif()
if(SHERD_SYSROOT)
  # try_compile projects see the toolchain file again, without the cache.
  set(SHERD_SYSROOT "${SHERD_SYSROOT}" CACHE PATH "The arm64 sysroot")
  set(ENV{SHERD_SYSROOT} "${SHERD_SYSROOT}")
  set(CMAKE_SYSROOT "${SHERD_SYSROOT}")
  set(CMAKE_FIND_ROOT_PATH "${SHERD_SYSROOT}")
  # pkg-config reads the sysroot's .pc files and prefixes the paths they give.
  set(ENV{PKG_CONFIG_LIBDIR}
      "${SHERD_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${SHERD_SYSROOT}/usr/share/pkgconfig")
  set(ENV{PKG_CONFIG_SYSROOT_DIR} "${SHERD_SYSROOT}")
  set(PKG_CONFIG_EXECUTABLE pkg-config)
  # The program's loader and libraries are the sysroot's.
  set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static -L "${SHERD_SYSROOT}")
else()
  set(PKG_CONFIG_EXECUTABLE aarch64-linux-gnu-pkg-config)
  # Not -L /usr/aarch64-linux-gnu: that loader with the multiarch libc hangs in pthread_create.
  set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static)
endif()
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
