#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Paper 001's ten glass objects (its Table 4.1) as the built-in glassware: each set broken,
# spliced by every path and scored (docs/thin-shards.md). Usage: scripts/glass-table.sh [DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
sherd=build/release/host/cli/sherd
root=${1:-$(mktemp -d)}
echo "set glass shards path seconds placed/true part_accuracy rotation_rmse_deg strays_left_out"
run() {
  local name=$1 glass=$2 shards=$3 seed=$4
  shift 4
  local dir=$root/$name
  rm -rf "$dir"
  "$sherd" fracture "builtin:$glass" --pieces "$shards" --seed "$seed" --out "$dir/set" --quiet "$@"
  for path in surface auto paper; do
    local flags=(--kind "$path")
    [ "$path" = paper ] && flags=(--kind contour --paper-contours)
    local start=$SECONDS
    "$sherd" splice "$dir/set" "${flags[@]}" --out "$dir/$path" --no-report --quiet
    "$sherd" evaluate "$dir/$path/assembly.json" --truth "$dir/set/truth.json" --json |
      python3 -c "import json, sys; e = json.load(sys.stdin); print('$name $glass $shards $path', $SECONDS - $start,
        f\"{e['placed']}/{e['fragments']}\", round(e['part_accuracy'], 3), round(e['rotation_rmse_deg'], 3),
        f\"{e['intruders_excluded']}/{e['intruders']}\")"
  done
}
run 1-jug bottle 11 1
run 2-bowl glassbowl 7 2 --intruders 1
run 3-jar beaker 13 3 --drop 1 --intruders 1
run 4-jug bottle 10 4
run 5-jar beaker 8 5 --drop 1
run 6-jar beaker 14 6 --drop 1
run 7-cup wineglass 9 7
run 8-cup wineglass 4 8
run 9-cup glassbowl 3 9
run 10-vase bottle 8 10 --drop 1
