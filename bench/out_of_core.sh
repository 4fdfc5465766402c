#!/usr/bin/env bash
# Out-of-core memory and speed (issue 4, item 7): synthetic uint8 volumes of N^3 (a sum of
# Gaussian blobs, bench/gen_gaussian_volume.cpp) generated on disk, bricked into .vdb, and
# extracted in core and out of core under a memory limit.
#
#   bench/out_of_core.sh BUILD_DIR            (SIZES="1024 2048" by default, LIMIT=512M)
#
# Reports per size: brick conversion MB/s; in-core and out-of-core seconds and peak RSS
# (/usr/bin/time -v); the out-of-core/in-core throughput ratio; active-brick fraction;
# and with the page cache dropped (root only), the cold extraction time against the
# time to read the .vdb file once (cat). Volumes go to $EG_BENCH_SCRATCH
# (default /tmp/edgegroups-bench): 1 GiB and 8 GiB of raw, plus their .vdb files.
set -euo pipefail
build=${1:?usage: bench/out_of_core.sh BUILD_DIR}
repo=$(cd "$(dirname "$0")/.." && pwd)
source "$repo/bench/lib.sh"
bench_require_cli "$build"
gen=$build/bench/gen_gaussian_volume
[ -x "$gen" ] || { echo "error: $gen not built (cmake --build $build --target gen_gaussian_volume)" >&2; exit 1; }
scratch=${EG_BENCH_SCRATCH:-/tmp/edgegroups-bench}
sizes=${SIZES:-1024 2048}
limit=${LIMIT:-512M}
iso=${ISO:-128}
mkdir -p "$scratch"

# Runs a command under /usr/bin/time -v; prints "seconds peak_rss_mib".
measure() {
  local log
  log=$(mktemp)
  /usr/bin/time -v "$@" >/dev/null 2>"$log" || { cat "$log" >&2; rm -f "$log"; return 1; }
  awk -F': ' '/Elapsed \(wall clock\)/ { n = split($2, t, ":"); s = 0; for (i = 1; i <= n; ++i) s = s * 60 + t[i] }
              /Maximum resident set size/ { rss = $2 / 1024 }
              END { printf "%.2f %.0f\n", s, rss }' "$log"
  rm -f "$log"
}

drop_caches() {
  if [ "$(id -u)" -eq 0 ] && [ -w /proc/sys/vm/drop_caches ]; then
    sync && echo 3 > /proc/sys/vm/drop_caches && return 0
  fi
  return 1
}

echo "| N | raw GiB | brick s (MB/s) | vdb MiB | active bricks | in-core s | in-core RSS MiB | out-of-core s | RSS MiB (limit $limit) | ooc/in-core throughput | raw streaming s / RSS MiB | cold: extract s / cat vdb s |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
for n in $sizes; do
  raw=$scratch/gauss${n}_${n}x${n}x${n}_uint8.raw
  vdb=$scratch/gauss${n}.vdb
  [ -f "$raw" ] || "$gen" --size "$n" -o "$raw"
  read -r brick_s _ < <(measure "$cli" brick "$raw" -o "$vdb" -q)
  raw_mb=$(( $(stat -c %s "$raw") / 1000000 ))
  vdb_mib=$(( $(stat -c %s "$vdb") / 1048576 ))
  out=$scratch/out_${n}.ply
  "$cli" extract "$vdb" -o "$out" --iso "$iso" --plain -q --memory-limit "$limit" --stats "$scratch/ooc_${n}.json"
  active=$(jq -r '"\(.bricks.active)/\(.bricks.count)"' "$scratch/ooc_${n}.json")
  if [ "$n" -le 1024 ]; then
    read -r in_s in_rss < <(measure "$cli" extract "$raw" -o "$out" --iso "$iso" --plain -q)
  else
    in_s="-"; in_rss="- (does not fit the limit)"
  fi
  read -r ooc_s ooc_rss < <(measure "$cli" extract "$vdb" -o "$out" --iso "$iso" --plain -q --memory-limit "$limit")
  read -r stream_s stream_rss < <(measure "$cli" extract "$raw" -o "$out" --iso "$iso" --plain -q --memory-limit "$limit")
  ratio="-"
  [ "$in_s" != "-" ] && ratio=$(awk -v a="$in_s" -v b="$ooc_s" 'BEGIN { printf "%.2f", a / b }')
  cold="-"
  if drop_caches; then
    read -r cold_s _ < <(measure "$cli" extract "$vdb" -o "$out" --iso "$iso" --plain -q --memory-limit "$limit")
    drop_caches
    read -r cat_s _ < <(measure cat "$vdb")
    cold="$cold_s / $cat_s"
  fi
  brick_mbs=$(awk -v b="$raw_mb" -v s="$brick_s" 'BEGIN { printf "%.0f", b / s }')
  echo "| $n | $(awk -v b="$raw_mb" 'BEGIN { printf "%.1f", b / 1073.741824 }') | $brick_s ($brick_mbs) | $vdb_mib | $active | $in_s | $in_rss | $ooc_s | $ooc_rss | $ratio | $stream_s / $stream_rss | $cold |"
  rm -f "$out"
done
