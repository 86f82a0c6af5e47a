#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The whole test suite, from a fresh Debian 12 machine: install, build the release and
# the asan (AddressSanitizer + UBSan, Clang) configurations with warnings as errors, and
# run every test in both - except the tests labelled `slow` (the full 24-view accuracy
# scan), which run in release only: the sanitizers see the same code in the short scans.
# The hardware backends' tests against real kernel subsystems (label `kernel`: V4L2 and
# GPIO under Debian's kernel in qemu, tests/kernel/run.sh) run in release only too.
# Last, the rig's program is cross-built for arm64 against a Debian arm64 sysroot, its unit
# tests and its arm64 .deb are run and checked under qemu-user, and one whole capture on the
# virtual rig goes through its command line (the other virtual-rig scans take minutes each
# under the emulator; they run natively above).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh --cross
bash scripts/test-kernel.sh build/test-kernel
export SHERD_WERROR=ON
for preset in release asan; do
  echo "=== $preset ==="
  cmake --preset "$preset" -DSHERD_BUILD_TESTS=ON >/dev/null
  cmake --build --preset "$preset"
  if [ "$preset" = asan ]; then
    ctest --preset "$preset" --parallel 2 --output-on-failure --label-exclude "slow|kernel"
  else
    ctest --preset "$preset" --parallel 2 --output-on-failure
  fi
done
echo "=== aarch64 ==="
bash scripts/arm64-sysroot.sh build/arm64-sysroot
SHERD_SYSROOT="$PWD/build/arm64-sysroot" cmake --preset aarch64 -DSHERD_BUILD_TESTS=ON >/dev/null
cmake --build --preset aarch64
ctest --preset aarch64 --parallel 2 --output-on-failure --label-exclude "slow|virtual-rig"
ctest --preset aarch64 --parallel 2 --output-on-failure --tests-regex '^Capture\.'
