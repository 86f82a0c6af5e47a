#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The whole test suite, from a fresh Debian 12 machine, with warnings as errors:
# 1. release (GCC): every test, including the hardware backends' tests against real kernel
#    subsystems (label `kernel`: V4L2 and GPIO under Debian's kernel in qemu, tests/kernel;
#    these run beside the sanitizer build below).
# 2. asan (AddressSanitizer + UBSan, Clang): the code that reads what users and other tools
#    hand it, common/ (formats, sessions, calibration, patterns, geometry, filters), every unit
#    case of it but the virtual world's own (label `sim`: ray casting, the built-in objects,
#    which read nothing a user hands in) and every fuzz target (libFuzzer, briefly).
#    SHERD_SANITIZE_ALL=1 sanitizes the host's and the device's libraries and their unit and
#    fault cases too (another half hour on two cores; the integration cases run in release
#    only either way).
# 3. aarch64: the rig's program cross-built against a Debian arm64 sysroot, its unit tests
#    and its arm64 .deb checked under qemu-user, and one whole capture on the virtual rig
#    through its command line (the other virtual-rig scans take minutes each under the
#    emulator; they run natively in 1).
# The two downloads (the test kernel, the arm64 sysroot) run beside the release build.
set -euo pipefail
cd "$(dirname "$0")/.."

# Where the time goes, phase by phase (CI must stay well inside its limit).
phase_start=$SECONDS
phase() {
  local now=$SECONDS
  echo "--- $1: $(((now - phase_start) / 60)) min $(((now - phase_start) % 60)) s (total $((now / 60)) min)"
  phase_start=$now
}
# A background step's log is shown when it fails; its status is the script's.
await() {
  local pid=$1 name=$2 log=$3
  if ! wait "$pid"; then
    cat "$log" >&2
    echo "test.sh: $name failed (log above)" >&2
    exit 1
  fi
}

bash scripts/install-deps.sh --cross
phase "dependencies"
mkdir -p build
bash scripts/test-kernel.sh build/test-kernel >build/test-kernel.log 2>&1 &
kernel_pid=$!
bash scripts/arm64-sysroot.sh build/arm64-sysroot >build/arm64-sysroot.log 2>&1 &
sysroot_pid=$!
export SHERD_WERROR=ON

echo "=== release ==="
# The benches (bench/, built by scripts/bench.sh) are not built here: a minute of the limit.
cmake --preset release -DSHERD_BUILD_TESTS=ON -DSHERD_BUILD_BENCH=OFF >/dev/null
cmake --build --preset release
phase "release build"
await "$kernel_pid" "the test kernel (scripts/test-kernel.sh)" build/test-kernel.log
phase "test kernel (waited for)"
ctest --preset release --parallel 2 --output-on-failure --label-exclude kernel
phase "release tests"

# The backends' tests in the test kernel (label kernel) run beside the sanitizer build. The
# guest's emulated CPU is one host thread, asleep through most of the turntable's pulses: run
# alone, it would leave a core idle for minutes. The build beside it runs at the lowest
# priority, so that the guest never waits for a compiler (its timers would jump).
ctest --preset release --label-regex kernel --output-on-failure >build/kernel-tests.log 2>&1 &
kernel_tests_pid=$!

echo "=== asan ==="
asan=(-DSHERD_BUILD_TESTS=ON -DSHERD_BUILD_SLOW_TESTS=OFF -DSHERD_WITH_CGAL=OFF
      "-DSHERD_TEST_LABELS_SKIP=integration;slow;virtual-rig;sim")
if [ "${SHERD_SANITIZE_ALL:-0}" != 1 ]; then
  asan+=(-DSHERD_BUILD_HOST=OFF -DSHERD_BUILD_DEVICE=OFF)
fi
cmake --preset asan "${asan[@]}" >/dev/null
nice -n 19 cmake --build --preset asan
phase "asan build"
await "$kernel_tests_pid" "the tests in the test kernel (ctest -L kernel)" build/kernel-tests.log
grep -E 'tests passed|Total Test time' build/kernel-tests.log
phase "kernel tests (waited for)"
ctest --preset asan --parallel 2 --output-on-failure --label-regex 'unit|fuzz|faults' --label-exclude 'slow|kernel'
phase "asan tests"

echo "=== aarch64 ==="
await "$sysroot_pid" "the arm64 sysroot (scripts/arm64-sysroot.sh)" build/arm64-sysroot.log
phase "arm64 sysroot (waited for)"
# Only what runs under the emulator is built: the unit cases and the one capture. The virtual
# world's own cases (label `sim`: ray casting, the built-in objects) are platform-neutral
# arithmetic that takes the emulator minutes; they run natively.
SHERD_SYSROOT="$PWD/build/arm64-sysroot" cmake --preset aarch64 -DSHERD_BUILD_TESTS=ON -DSHERD_BUILD_SLOW_TESTS=OFF \
  "-DSHERD_TEST_LABELS_SKIP=virtual-rig;slow;sim;faults" >/dev/null
cmake --build --preset aarch64
phase "aarch64 build"
# One run, so that the capture (minutes under the emulator) overlaps the unit cases.
ctest --preset aarch64 --parallel 2 --output-on-failure --label-regex '^(unit|packaging|emulated)$' --label-exclude 'slow|sim'
phase "aarch64 tests"
echo "--- total: $((SECONDS / 60)) min $((SECONDS % 60)) s"
