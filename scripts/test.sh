#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The whole test suite, from a fresh Debian 12 machine: install, build the release and
# the asan (AddressSanitizer + UBSan, Clang) configurations with warnings as errors, and
# run every test in both - except the tests labelled `slow` (the full 24-view accuracy
# scan), which run in release only: the sanitizers see the same code in the short scans.
# The hardware backends' tests against real kernel subsystems (label `kernel`: V4L2 and
# GPIO under Debian's kernel in qemu, tests/kernel/run.sh) run in release only too.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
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
