#!/usr/bin/env bash
# The repair pass (engine/repair.h) on the paper's four datasets: quality, isovalue error
# and time of the default quality mode with and without the pass, and the extraction's
# throughput beside VTK's vtkFlyingEdges3D (plain MC, its only mode).
#
# Usage: bench/repair_report.sh [BUILD_DIR]        (default: build)
#   EG_DATA_DIR  folder of the volumes (bench/lib.sh); datasets not there are skipped
#   THREADS      thread counts for the throughput columns (default "1 2")
#   REPEAT       extractions per throughput figure, best warm run kept (default 5)
#   MODES        allocator modes, as bench/run_throughput.sh (default "default warmheap":
#                warmheap keeps freed memory mapped, so warm runs take no page faults)
#   ONLY         run only the datasets whose name or label contains this string
# Datasets: the "paper" set of bench/datasets.tsv. Needs BUILD/edgegroups and
# BUILD/bench/eg_throughput; BUILD/bench/vtk_throughput adds the VTK column when present.
# Throughput: warm runs in one process (bench/README.md), the repair pass included; the
# CLI's single cold run would mostly time set-up.
# Prints Markdown on stdout (bench/results/repair.md holds a run of it).
. "$(dirname "$0")/lib.sh"
bench_build "${1:-}"
bench_require_cli
bench_require_data
REPEAT=${REPEAT:-5}
MODES=${MODES:-"default warmheap"}
eg=$(bench_tool eg_throughput)
vtk=$build/bench/vtk_throughput
[ -x "$vtk" ] || { echo "note: $vtk not built (VTK missing?): no VTK column" >&2; vtk=; }
bench_cases paper

# label | flags (on top of the default quality mode)
modes=(
  "quality, no repair|--no-repair"
  "quality + repair|--repair"
)

extract() {  # file iso spacing threads flags -> stats in $tmp/s.json
  # shellcheck disable=SC2086  # spacing and flags are several words
  "$cli" extract "$data/$1" -o "$tmp/m.ply" --iso "$2" --spacing $3 --threads "$4" $5 -q --stats "$tmp/s.json"
}

mvox() {  # binary file iso spacing threads [flags] -> Mvoxel/s of the best warm run
  # shellcheck disable=SC2086  # flags are several words
  env "$(bench_malloc_env "$alloc")" "$1" --file "$data/$2" --iso "$3" --spacing "${4// /,}" --threads "$5" \
    --repeat "$REPEAT" ${6:-} | jq '.mvoxels_per_second'
}

echo "### Quality and isovalue error (default quality mode: dynamic table, gain 0.3, Macet projection 0.5)"
echo
echo "| dataset | mode | worst q | p01 | q < 0.1 | q < 0.3 | isovalue error min/max | vertices changed | passes | fold-overs left | pass seconds (1 thread) |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for row in "${cases[@]}"; do
  IFS=$'\t' read -r _ _ file _ iso spacing label <<<"$row"
  for m in "${modes[@]}"; do
    extract "$file" "$iso" "$spacing" 1 "${m#*|}"
    jq -r --arg l "$label" --arg m "${m%%|*}" '
      "| \($l) | \($m) | \(.quality.min * 10000 | round / 10000) | \(.quality.p01 * 10000 | round / 10000) | \(.quality.below_0_1) | \(.quality.histogram[0:6] | add) | \(.isovalue_error.min * 1000 | round / 1000)/\(.isovalue_error.max * 1000 | round / 1000) | \(.repair.vertices_changed) | \(.repair.passes) | \(.repair.foldovers) | \(.repair.seconds * 1000 | round / 1000) |"' \
      "$tmp/s.json"
  done
done

for alloc in $MODES; do
  echo
  echo "### Throughput, Mvoxel/s, allocator: $alloc (bench/eg_throughput --mode, bench/vtk_throughput; best warm run of $REPEAT)"
  echo
  printf '| dataset | threads | plain MC | quality, no repair | quality + repair |'
  [ -n "$vtk" ] && printf ' VTK FlyingEdges3D | quality + repair / VTK |'
  echo
  printf '|---|---|---|---|---|'; [ -n "$vtk" ] && printf -- '---|---|'; echo
  for row in "${cases[@]}"; do
    IFS=$'\t' read -r _ _ file _ iso spacing label <<<"$row"
    for t in $THREADS; do
      plain=$(mvox "$eg" "$file" "$iso" "$spacing" "$t" "--mode plain")
      norep=$(mvox "$eg" "$file" "$iso" "$spacing" "$t" "--mode quality")
      rep=$(mvox "$eg" "$file" "$iso" "$spacing" "$t" "--mode repair")
      printf '| %s | %s | %s | %s | %s |' "$label" "$t" "$plain" "$norep" "$rep"
      if [ -n "$vtk" ]; then
        v=$(mvox "$vtk" "$file" "$iso" "$spacing" "$t")
        printf ' %s | %.2f |' "$v" "$(jq -n "$rep / $v")"
      fi
      echo
    done
  done
done
