#!/usr/bin/env bash
# Fraction of bricks active at the paper isovalues: the span-space index reads only these.
# The "paper" set of bench/datasets.tsv, unpacked to raw files (the out-of-core path reads
# raw in place), plus the Gaussian volumes of the "ooc" set that bench/out_of_core.sh has
# left in $EG_BENCH_SCRATCH. Results: bench/results/active_bricks.md.
#
#   bench/active_bricks.sh [BUILD_DIR]             (default: build)
. "$(dirname "$0")/lib.sh"
bench_build "${1:-}"
bench_require_cli
bench_require_data
bench_cases paper
paper=("${cases[@]}")
SIZES=${SIZES:-1024} bench_cases ooc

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
for c in "${paper[@]}"; do
  IFS=$'\t' read -r _ _ file _ iso _ <<<"$c"
  gunzip -c "$data/$file" >"$tmp/${file%.gz}"  # the reader takes dims and type from the name
  row "$tmp/${file%.gz}" "${file%.raw.gz}" "$iso"
  rm -f "$tmp/${file%.gz}"
done
for c in "${cases[@]}"; do
  IFS=$'\t' read -r name _ _ size iso _ <<<"$c"
  big=$(bench_gauss_raw "$size")
  [ ! -f "$big" ] || row "$big" "gauss$size" "$iso"
done
