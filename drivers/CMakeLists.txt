# SPDX-License-Identifier: GPL-3.0-or-later
# The rig's devices behind three interfaces (devices.h), and the backends this build has
# (builtin_backends.cc names them). The virtual rig and the V4L2 camera need no library (V4L2
# only the kernel's uapi headers); each other backend is a build option, as libcamera's
# pipelines are: the libcamera camera needs libcamera 0.0.3 (LGPL-2.1-or-later), the GPIO
# turntable libgpiod 1.6, the KMS projector libdrm, the DLPC350 projector libusb-1.0.
# The stepper's motion profile and the DLPC350's command encoding are plain code, built
# always so that their unit tests run in every build.
sherd_library(sherd_drivers SOURCES devices.cc builtin_backends.cc sim/sim_rig.cc
  v4l2/pixel_format.cc v4l2/v4l2_camera.cc gpio/stepper_profile.cc dlpc350/dlpc350_protocol.cc
  PUBLIC sherd_sim)
function(sherd_backend option package module)
  if(${option})
    pkg_check_modules(${package} REQUIRED IMPORTED_TARGET GLOBAL ${module})
    target_sources(sherd_drivers PRIVATE ${ARGN})
    target_link_libraries(sherd_drivers PRIVATE PkgConfig::${package})
    target_compile_definitions(sherd_drivers PRIVATE ${option}=1)
  endif()
endfunction()
sherd_backend(SHERD_WITH_LIBCAMERA LIBCAMERA libcamera>=0.0.3 libcamera/libcamera_camera.cc)
sherd_backend(SHERD_WITH_GPIO GPIOD libgpiod>=1.6 gpio/gpio_turntable.cc)
sherd_backend(SHERD_WITH_KMS DRM libdrm kms/kms_projector.cc)
sherd_backend(SHERD_WITH_DLPC350 USB libusb-1.0 dlpc350/dlpc350_projector.cc)
