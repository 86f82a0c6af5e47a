#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# The main job on the virtual rig, from a fresh Debian 12 machine: install, build, capture
# one view of the built-in amphora with its raw images and ground truth (demo/session), and
# scan it all round in 24 views (demo/scan), register and fuse the scan into one model
# (demo/model/amphora.ply), then break the amphora into seven pieces (demo/broken), splice
# them back together (demo/spliced, with report.html) and score that against the truth.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake --preset release -DSHERD_BUILD_TESTS=OFF -DSHERD_BUILD_BENCH=OFF >/dev/null
cmake --build --preset release --target sherd-scan sherd
# The two programs (tests/CMakeLists.txt's demo_programs test checks these paths).
scan=./build/release/device/sherd-scan
sherd=./build/release/host/cli/sherd

out=demo/session
rm -rf "$out" demo/scan demo/model demo/broken demo/spliced
mkdir -p demo
"$scan" capture --rig sim --object builtin:amphora --save-raw --out "$out"
"$sherd" info "$out/views/000.ply"
echo "session written to $out: views/000.ply (the decoded cloud), raw/000/*.png (pattern images),"
echo "truth/ (true point map and mesh), calibration.json"
"$scan" scan --rig sim --object builtin:amphora --views 24 --out demo/scan
echo "24-view scan written to demo/scan: views/000.ply ... views/023.ply, journal.jsonl, session.json"
"$sherd" register demo/scan --out demo/model/amphora.ply --mesh demo/model/amphora_mesh.ply
echo "model written to demo/model/amphora.ply (object frame, with normals) with a watertight mesh (amphora_mesh.ply); the registration's record in demo/model/amphora.json"
"$sherd" fracture builtin:amphora --pieces 7 --seed 2 --out demo/broken
"$sherd" splice demo/broken --out demo/spliced
"$sherd" evaluate demo/spliced/assembly.json --truth demo/broken/truth.json
echo "seven pieces under random poses in demo/broken (truth.json: where they belong), put back together in"
echo "demo/spliced: assembly.json, assembled.ply (a colour per piece) and report.html (pictures, match graph)"
