#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Makes the Debian 12 arm64 sysroot the rig's program is cross-built against and its tests run
# in (under qemu-user): the -dev packages the device program needs, extracted with mmdebstrap
# from this machine's own apt sources, so the libraries match what the board installs.
# Multiarch alone cannot do it: libopencv-dev:arm64 does not install beside the amd64 one.
# Usage: arm64-sysroot.sh DIR   (does nothing if DIR was made with the same packages; about 1.1 GB)
set -euo pipefail
root=$(realpath -m "$1")

PACKAGES=(
  libc6-dev libstdc++-12-dev
  libeigen3-dev libembree-dev libnanoflann-dev libtbb-dev libopencv-dev
  nlohmann-json3-dev libcli11-dev libtoml11-dev libcpp-httplib-dev libgtest-dev libgmock-dev
  libgpiod-dev libdrm-dev libusb-1.0-0-dev libcamera-dev
)
# Made already, with these packages: nothing to do.
[ -e "$root/.complete" ] && [ "$(cat "$root/.complete")" = "${PACKAGES[*]}" ] && exit 0

# The machine's sources (one-line or deb822 files) as mmdebstrap mirrors, security updates
# included: the sysroot must hold the versions an up-to-date board has.
sources=()
for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
  [ -s "$f" ] && grep -q '^[^#]' "$f" && sources+=("$f")
done
[ "${#sources[@]}" -gt 0 ] || { echo "arm64-sysroot: no apt sources on this machine" >&2; exit 1; }

rm -rf "$root"
include=$(IFS=,; echo "${PACKAGES[*]}")
mmdebstrap --variant=extract --arch=arm64 --include="$include" --skip=cleanup/apt/cache \
  bookworm "$root" "${sources[@]}"

# Links that dpkg's alternatives would make on the board (the extract variant runs no scripts).
multiarch="$root/usr/lib/aarch64-linux-gnu"
for lib in blas/libblas.so.3 lapack/liblapack.so.3; do
  [ -e "$multiarch/$lib" ] && ln -sf "$lib" "$multiarch/$(basename "$lib")"
done

# A dpkg database of the extracted packages, for dpkg-shlibdeps (the Depends of the arm64
# .deb): each package's status, its files (as paths inside the sysroot) and its shlibs and
# symbols files.
admin="$root/var/lib/dpkg-cross"
mkdir -p "$admin/info" "$admin/updates"
echo 1 > "$admin/info/format"  # the multiarch layout: info/PACKAGE:ARCH.list
: > "$admin/status"
echo arm64 > "$admin/arch"
control=$(mktemp -d)
for deb in "$root"/var/cache/apt/archives/*.deb; do
  rm -rf "$control"/*
  dpkg-deb -e "$deb" "$control"
  pkg=$(sed -n 's/^Package: //p' "$control/control")
  name=$pkg
  grep -q '^Multi-Arch: same' "$control/control" && name="$pkg:$(sed -n 's/^Architecture: //p' "$control/control")"
  { grep -v '^ ' "$control/control"; echo "Status: install ok installed"; echo; } >> "$admin/status"
  dpkg-deb --fsys-tarfile "$deb" | tar -t | sed -e 's|^\./|/|' -e 's|/$||' -e "s|^|$root|" \
    > "$admin/info/$name.list"
  for f in shlibs symbols; do
    [ -e "$control/$f" ] && cp "$control/$f" "$admin/info/$name.$f"
  done
done
rm -rf "$control"
rm -f "$root"/var/cache/apt/archives/*.deb
echo "${PACKAGES[*]}" > "$root/.complete"
echo "arm64 sysroot ready: $root ($(du -sh "$root" | cut -f1))"
