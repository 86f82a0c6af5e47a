#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Installs the Debian 12 packages Sherd builds and tests with. Safe to run again: it only
# touches apt when something is missing. With --cross, also what the rig's arm64 build needs
# (scripts/test.sh cross-builds the device program and runs its tests under qemu-user).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  clang libclang-rt-14-dev                     # the asan preset and the libFuzzer targets
  libeigen3-dev libembree-dev libnanoflann-dev libtbb-dev
  libopencv-dev libopencv-contrib-dev
  nlohmann-json3-dev libcli11-dev libtoml11-dev
  libcgal-dev                                  # the host's CGAL mesher (header-only, GPL-3+)
  libcairo2-dev                                # the host's drawings: SVG, PDF and PNG (sherd draw, sherd profile)
  libgtest-dev libgmock-dev libbenchmark-dev
  libgpiod-dev                                 # the GPIO turntable (libgpiod 1.6)
  libdrm-dev                                   # the KMS projector
  libusb-1.0-0-dev                             # the DLPC350 projector
  libcamera-dev libcamera-ipa                  # the libcamera camera (0.0.3); its vimc IPA for tests/kernel
  libcpp-httplib-dev                           # sherd-scan serve: the rig's web page
  chromium python3                             # its test drives the page in headless Chromium
  qemu-system-x86 busybox-static cpio kmod     # the hardware backends' tests in a real kernel (tests/kernel)
  dpkg-dev file systemd                        # the .deb packages (dpkg-shlibdeps; cpack finds programs with file) and their service's check
)
if [ "${1:-}" = --cross ]; then
  PACKAGES+=(g++-aarch64-linux-gnu qemu-user-static mmdebstrap)  # scripts/arm64-sysroot.sh
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -gt 0 ]; then
  echo "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
