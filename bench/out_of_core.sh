#!/usr/bin/env bash
# Out-of-core memory and speed: synthetic uint8 volumes of N^3 (a sum of Gaussian blobs,
# bench/gen_gaussian_volume.cpp) generated on disk, bricked into .vdb, and extracted in
# core and out of core under a memory limit. Results: bench/results/out_of_core.md.
#
#   bench/out_of_core.sh [BUILD_DIR]          (default: build)
#
# The sizes and the isovalue are the "gauss" row of bench/datasets.tsv ("ooc" set:
# 1024 and 2048, iso 128); SIZES, ISO override them; LIMIT is the memory limit (512M).
#
# Reports per size: brick conversion MB/s and peak RSS; in-core read, extraction and
# write seconds (--stats) and peak RSS (/usr/bin/time -v); the out-of-core extraction
# from .vdb (its --stats seconds include reading the tiles and writing the mesh) and its
# peak RSS; the throughput ratio against in-core extraction + write (the same work once
# the volume is in memory) and against in-core extraction alone; the raw file read in
# place; and with the page cache dropped (root only), the cold extraction against the
# time to read the tiles it read once (cat of the whole file, scaled by the share of the
# file it read: bricks.file_bytes_read). Volumes go to $EG_BENCH_SCRATCH
# (default /tmp/edgegroups-bench): 1 GiB and 8 GiB of raw, plus their .vdb files.
. "$(dirname "$0")/lib.sh"
bench_build "${1:-}"
bench_require_cli
gen=$(bench_tool gen_gaussian_volume)
limit=${LIMIT:-512M}
mkdir -p "$scratch"
bench_cases ooc

# measure CMD...: runs CMD under /usr/bin/time -v; prints "seconds peak_rss_mib".
measure() {
  bench_time_v "$tmp/time.txt" "$@" >/dev/null 2>"$tmp/measure.err" || { cat "$tmp/measure.err" >&2; return 1; }
  echo "$(bench_wall_seconds "$tmp/time.txt") $(bench_peak_rss_kb "$tmp/time.txt" | awk '{ printf "%.0f", $1 / 1024 }')"
}

drop_caches() {
  if [ "$(id -u)" -eq 0 ] && [ -w /proc/sys/vm/drop_caches ]; then
    sync && echo 3 > /proc/sys/vm/drop_caches && return 0
  fi
  return 1
}

# A value of a --stats JSON file, by jq path (e.g. .timing.seconds).
json() { jq -r "$2" "$1"; }

echo "| N | raw GiB | brick s (MB/s), RSS MiB | vdb MiB | active bricks | in core: read / extract / write s, RSS MiB | .vdb out of core: extract s (wall), RSS MiB | throughput vs in core: extract+write / extract only | raw in place: s, RSS MiB | cold .vdb: extract s / read the tiles it read once s |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for c in "${cases[@]}"; do
  IFS=$'\t' read -r _ _ _ n iso _ <<<"$c"
  iso=${ISO:-$iso}
  raw=$(bench_gauss_raw "$n")
  vdb=$scratch/gauss${n}.vdb
  [ -f "$raw" ] || "$gen" --size "$n" -o "$raw"
  read -r brick_s brick_rss < <(measure "$cli" brick "$raw" -o "$vdb" -q)
  raw_mb=$(( $(stat -c %s "$raw") / 1000000 ))
  vdb_bytes=$(stat -c %s "$vdb")
  out=$scratch/out_${n}.ply
  ooc_json=$scratch/ooc_${n}.json
  "$cli" extract "$vdb" -o "$out" --iso "$iso" --plain -q --memory-limit "$limit" --stats "$ooc_json"  # warm the page cache
  read -r ooc_wall ooc_rss < <(measure "$cli" extract "$vdb" -o "$out" --iso "$iso" --plain -q --memory-limit "$limit" --stats "$ooc_json")
  ooc_s=$(json "$ooc_json" .timing.seconds)
  active=$(json "$ooc_json" '"\(.bricks.active)/\(.bricks.count)"')
  in_cell="- (does not fit the limit)"
  ratio="-"
  if [ "$n" -le 1024 ]; then
    in_json=$scratch/in_${n}.json
    read -r _ in_rss < <(measure "$cli" extract "$raw" -o "$out" --iso "$iso" --plain -q --stats "$in_json")
    in_read=$(json "$in_json" .timing.read_seconds)
    in_s=$(json "$in_json" .timing.seconds)
    in_write=$(json "$in_json" .timing.write_seconds)
    in_cell=$(awk -v r="$in_read" -v e="$in_s" -v w="$in_write" -v m="$in_rss" 'BEGIN { printf "%.2f / %.2f / %.2f, %s", r, e, w, m }')
    ratio=$(awk -v e="$in_s" -v w="$in_write" -v o="$ooc_s" 'BEGIN { printf "%.2f / %.2f", (e + w) / o, e / o }')
  fi
  read -r stream_s stream_rss < <(measure "$cli" extract "$raw" -o "$out" --iso "$iso" --plain -q --memory-limit "$limit")
  cold="- (needs root)"
  if drop_caches; then
    cold_json=$scratch/cold_${n}.json
    "$cli" extract "$vdb" -o "$out" --iso "$iso" --plain -q --memory-limit "$limit" --stats "$cold_json"
    drop_caches
    read -r cat_s _ < <(measure cat "$vdb")
    # The tiles an extraction reads are a share of the file: their cold read time is that
    # share of reading the whole file once.
    cold=$(awk -v e="$(json "$cold_json" .timing.seconds)" -v c="$cat_s" -v b="$(json "$cold_json" .bricks.file_bytes_read)" \
      -v f="$vdb_bytes" 'BEGIN { t = c * b / f; printf "%.2f / %.2f (ratio %.1f)", e, t, e / t }')
  fi
  brick_mbs=$(awk -v b="$raw_mb" -v s="$brick_s" 'BEGIN { printf "%.0f", b / s }')
  echo "| $n | $(awk -v b="$raw_mb" 'BEGIN { printf "%.1f", b / 1073.741824 }') | $brick_s ($brick_mbs), $brick_rss | $(( vdb_bytes / 1048576 )) | $active | $in_cell | $(printf '%.2f' "$ooc_s") ($ooc_wall), $ooc_rss | $ratio | $stream_s, $stream_rss | $cold |"
  rm -f "$out"
done
