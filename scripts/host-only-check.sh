#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Builds the host tool alone in a clean Debian 12 chroot that has none of the rig's libraries
# (libcamera, libgpiod, libdrm, libusb, toml11), and runs it once: the proof that
# `-DSHERD_BUILD_DEVICE=OFF` needs nothing of the device's. Slow (a chroot of ~1.5 GB and a
# full build), so it is not part of scripts/test.sh. As root. Usage: host-only-check.sh DIR
set -euo pipefail
root=$(realpath -m "${1:?usage: host-only-check.sh DIR}")
src=$(cd "$(dirname "$0")/.." && pwd)

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libeigen3-dev libembree-dev libnanoflann-dev libtbb-dev libopencv-dev
  nlohmann-json3-dev libcli11-dev libcgal-dev
)
sources=()
for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
  [ -s "$f" ] && grep -q '^[^#]' "$f" && sources+=("$f")
done
if [ ! -e "$root/.complete" ]; then
  rm -rf "$root"
  mmdebstrap --variant=apt --include="$(IFS=,; echo "${PACKAGES[*]}")" bookworm "$root" "${sources[@]}"
  touch "$root/.complete"
fi
for lib in libcamera-dev libgpiod-dev libdrm-dev libusb-1.0-0-dev libtoml11-dev; do
  if chroot "$root" dpkg-query -W -f='${Status}' "$lib" 2>/dev/null | grep -q "install ok installed"; then
    echo "host-only-check: $lib is in the chroot; the check would prove nothing" >&2
    exit 1
  fi
done
rm -rf "$root/src" "$root/build"
mkdir -p "$root/src"
git -C "$src" archive HEAD | tar -x -C "$root/src"
chroot "$root" sh -c 'cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSHERD_BUILD_DEVICE=OFF \
  -DSHERD_BUILD_TESTS=OFF -DSHERD_WERROR=ON >/dev/null && cmake --build /build --target sherd'
chroot "$root" sh -c '/build/host/cli/sherd info /src/tests/fixtures/open3d_box_mesh.ply'
if chroot "$root" ldd /build/host/cli/sherd | grep -E 'libcamera|libgpiod|libdrm|libusb'; then
  echo "host-only-check: sherd links a rig library" >&2
  exit 1
fi
echo "host-only-check: sherd built and ran with none of the rig's libraries"
