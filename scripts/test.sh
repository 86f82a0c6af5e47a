#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The whole test suite, from a fresh Debian 12 machine: install, build the release and
# the asan (AddressSanitizer + UBSan, Clang) configurations with warnings as errors. Release
# runs every test. The sanitizers run where they add coverage: every unit case, every fuzz
# target (libFuzzer, briefly), and the cases that break the rig on purpose (label `faults`);
# the integration cases (whole scans, whole splicing sets, the command lines) and the CGAL
# mesher, whose code is third-party headers, run in release only.
# The hardware backends' tests against real kernel subsystems (label `kernel`: V4L2 and
# GPIO under Debian's kernel in qemu, tests/kernel/run.sh) run in release only too.
# Last, the rig's program is cross-built for arm64 against a Debian arm64 sysroot, its unit
# tests and its arm64 .deb are run and checked under qemu-user, and one whole capture on the
# virtual rig goes through its command line (the other virtual-rig scans take minutes each
# under the emulator; they run natively above).
set -euo pipefail
cd "$(dirname "$0")/.."

# Where the time goes, phase by phase (CI must stay well inside its limit).
phase_start=$SECONDS
phase() {
  local now=$SECONDS
  echo "--- $1: $(((now - phase_start) / 60)) min $(((now - phase_start) % 60)) s (total $((now / 60)) min)"
  phase_start=$now
}

bash scripts/install-deps.sh --cross
phase "dependencies"
bash scripts/test-kernel.sh build/test-kernel
phase "test kernel and initramfs"
export SHERD_WERROR=ON
for preset in release asan; do
  echo "=== $preset ==="
  options=(-DSHERD_BUILD_TESTS=ON)
  if [ "$preset" = asan ]; then
    options+=(-DSHERD_BUILD_SLOW_TESTS=OFF -DSHERD_WITH_CGAL=OFF "-DSHERD_TEST_LABELS_SKIP=integration;slow")
  fi
  cmake --preset "$preset" "${options[@]}" >/dev/null
  cmake --build --preset "$preset"
  phase "$preset build"
  if [ "$preset" = asan ]; then
    ctest --preset "$preset" --parallel 2 --output-on-failure --label-exclude "slow|kernel"
  else
    ctest --preset "$preset" --parallel 2 --output-on-failure
  fi
  phase "$preset tests"
done
echo "=== aarch64 ==="
bash scripts/arm64-sysroot.sh build/arm64-sysroot
phase "arm64 sysroot"
# Only what runs under the emulator is built: the unit cases and the one capture (the other
# virtual-rig scans take minutes each under qemu-user; they run natively above).
SHERD_SYSROOT="$PWD/build/arm64-sysroot" cmake --preset aarch64 -DSHERD_BUILD_TESTS=ON -DSHERD_BUILD_SLOW_TESTS=OFF \
  "-DSHERD_TEST_LABELS_SKIP=virtual-rig;slow" >/dev/null
cmake --build --preset aarch64
phase "aarch64 build"
ctest --preset aarch64 --parallel 2 --output-on-failure --label-exclude "slow|virtual-rig"
ctest --preset aarch64 --parallel 2 --output-on-failure --tests-regex '^Capture\.'
phase "aarch64 tests"
