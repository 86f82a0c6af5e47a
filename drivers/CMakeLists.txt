# SPDX-License-Identifier: GPL-3.0-or-later
# The V4L2 camera needs only the kernel's uapi headers; the libcamera camera libcamera 0.0.3
# (LGPL-2.1-or-later), the GPIO turntable libgpiod 1.6, the KMS projector libdrm, the
# DLPC350 libusb.
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET GLOBAL libgpiod>=1.6)
pkg_check_modules(DRM REQUIRED IMPORTED_TARGET GLOBAL libdrm)
pkg_check_modules(USB REQUIRED IMPORTED_TARGET GLOBAL libusb-1.0)
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET GLOBAL libcamera>=0.0.3)
add_library(sherd_drivers devices.cc sim/sim_rig.cc v4l2/pixel_format.cc v4l2/v4l2_camera.cc
  libcamera/libcamera_camera.cc
  gpio/stepper_profile.cc gpio/gpio_turntable.cc kms/kms_projector.cc
  dlpc350/dlpc350_protocol.cc dlpc350/dlpc350_projector.cc)
target_link_libraries(sherd_drivers PUBLIC sherd_common PRIVATE sherd_warnings PkgConfig::GPIOD PkgConfig::DRM PkgConfig::USB PkgConfig::LIBCAMERA)
target_precompile_headers(sherd_drivers PRIVATE ${SHERD_PRECOMPILED})
