#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Builds and runs the benchmarks, with the peers they compare against.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
# The peers: Open3D (python3-open3d), OpenCV's structured_light (libopencv-contrib-dev) and
# PCL (libpcl-dev, large: only the benchmarks need it).
for p in python3-open3d libpcl-dev; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$p"
  fi
done
cmake --preset release -DSHERD_BUILD_BENCH=ON >/dev/null
cmake --build --preset release --target render_bench ply_bench decode_bench sequence_bench denoise_bench scan_bench register_bench multiway_bench mesh_bench splice_bench calibrate_bench draw_bench
./build/release/bench/render_bench
./build/release/bench/ply_bench
./build/release/bench/decode_bench
./build/release/bench/sequence_bench
./build/release/bench/denoise_bench
./build/release/bench/scan_bench
./build/release/bench/register_bench
./build/release/bench/multiway_bench
./build/release/bench/mesh_bench
./build/release/bench/splice_bench
./build/release/bench/calibrate_bench
./build/release/bench/draw_bench
