#!/usr/bin/env bash
# Fraction of bricks active at the paper isovalues (issue 4, item 2): the span-space index
# reads only these. Paper datasets from ../shared/data, unpacked to raw files (the
# out-of-core path reads raw in place), plus the 1024^3 Gaussian volume of
# bench/out_of_core.sh when it exists in $EG_BENCH_SCRATCH.
#
#   bench/active_bricks.sh BUILD_DIR
set -euo pipefail
build=${1:?usage: bench/active_bricks.sh BUILD_DIR}
repo=$(cd "$(dirname "$0")/.." && pwd)
source "$repo/bench/lib.sh"
bench_require_cli "$build"
data=$(bench_data_dir "$repo")
[ -n "$data" ] || { echo "no data folder: skipping (set EG_DATA_DIR)"; exit 0; }
scratch=${EG_BENCH_SCRATCH:-/tmp/edgegroups-bench}
tmp=$(mktemp -d /tmp/active_bricks.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

cases=("silicium_98x34x34_uint8 140.5" "engine_256x256x128_uint8 49.5" "bonsai_256x256x256_uint8 49.5"
       "lobster_301x324x56_uint8 30.5")
echo "| volume | iso | brick 32: active / bricks | brick 64: active / bricks |"
echo "|---|---|---|---|"
row() {  # raw-path label iso
  printf '| %s | %s |' "$2" "$3"
  for b in 32 64; do
    "$cli" extract "$1" --iso "$3" --plain --brick "$b" -q -o "$tmp/m.ply" --stats "$tmp/s.json"
    jq -r '"\(.bricks.active) / \(.bricks.count) (\(100 * .bricks.active / .bricks.count | floor) %)"' "$tmp/s.json" | tr -d '\n'
    printf ' |'
  done
  echo
}
for c in "${cases[@]}"; do
  read -r name iso <<<"$c"
  gunzip -c "$data/$name.raw.gz" > "$tmp/$name.raw"
  row "$tmp/$name.raw" "$name" "$iso"
  rm -f "$tmp/$name.raw"
done
big=$scratch/gauss1024_1024x1024x1024_uint8.raw
[ -f "$big" ] && row "$big" gauss1024 128
exit 0
