#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Builds and runs the benchmarks, with the peers they compare against.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
if ! dpkg-query -W -f='${Status}' python3-open3d 2>/dev/null | grep -q "install ok installed"; then
  apt-get install -y -q --no-install-recommends python3-open3d
fi
cmake --preset release -DSHERD_BUILD_BENCH=ON >/dev/null
cmake --build --preset release --target render_bench ply_bench decode_bench
./build/release/bench/render_bench
./build/release/bench/ply_bench
./build/release/bench/decode_bench
