#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The main job on the virtual rig, from a fresh Debian 12 machine: install, build, and
# capture a view of the built-in amphora into demo/session: the raw pattern images, the
# decoded partial cloud, the calibration and the true point map.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake --preset release -DSHERD_BUILD_TESTS=OFF -DSHERD_BUILD_BENCH=OFF >/dev/null
cmake --build --preset release --target sherd-scan sherd

out=demo/session
rm -rf "$out"
mkdir -p demo
./build/release/device/sherd-scan capture --rig sim --object builtin:amphora --save-raw --out "$out"
./build/release/host/sherd info "$out/views/000.ply"
echo "session written to $out: views/000.ply (the decoded cloud), raw/000/*.png (pattern images),"
echo "truth/ (true point map and mesh), calibration.json"
