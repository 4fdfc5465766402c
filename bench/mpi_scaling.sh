#!/usr/bin/env bash
# edgegroups-mpi on 1 and 2 ranks of this machine: the synthetic uint8 volumes of N^3
# (bench/gen_gaussian_volume.cpp, the "gauss" row of bench/datasets.tsv) extracted from
# the raw file, plain and quality --no-repair, against `edgegroups extract` out of core
# with the same flags. Results and the cluster model: bench/results/scaling.md.
#
#   bench/mpi_scaling.sh [BUILD_DIR]       (default: build; SIZES="512 1024", ISO=128,
#                                           RANKS="1 2", LIMIT=512M per rank)
#
# Per run: wall seconds, whether the file equals the single-process one (cmp), and from
# --stats per rank: bricks, estimated cost, extraction seconds, bytes read, seam bytes
# sent, peak RSS; load balance = slowest rank's extraction time / mean.
. "$(dirname "$0")/lib.sh"
bench_build "${1:-}"
bench_require_cli
gen=$(bench_tool gen_gaussian_volume)
mpi_cli=$build/edgegroups-mpi
[ -x "$mpi_cli" ] || bench_die "$mpi_cli not found (install libopenmpi-dev, reconfigure, build edgegroups_mpi_cli)"
limit=${LIMIT:-512M}
iso=${ISO:-128}
mkdir -p "$scratch"

wall() {  # CMD...: wall seconds of CMD
  bench_time_v "$tmp/time.txt" "$@" >/dev/null 2>"$tmp/err" || { cat "$tmp/err" >&2; return 1; }
  bench_wall_seconds "$tmp/time.txt"
}

echo "| N | mode | ranks | wall s | same bytes | triangles | per rank: bricks / est. cost share / extract s / read MiB / seam KiB sent / peak RSS MiB | balance |"
echo "|---|---|---|---|---|---|---|---|"
for n in ${SIZES:-512 1024}; do
  raw=$(bench_gauss_raw "$n")
  [ -f "$raw" ] || "$gen" --size "$n" -o "$raw"
  for mode in --plain --no-repair; do
    ref=$scratch/mpi_ref_${n}.ply
    "$cli" extract "$raw" -o "$ref" --iso "$iso" $mode -q --memory-limit "$limit"  # also warms the page cache
    single=$(wall "$cli" extract "$raw" -o "$ref" --iso "$iso" $mode -q --memory-limit "$limit")
    echo "| $n | $mode | single process | $single | - | - | - | - |"
    for ranks in ${RANKS:-1 2}; do
      out=$scratch/mpi_out_${n}.ply
      stats=$tmp/s.json
      s=$(wall mpirun --allow-run-as-root --oversubscribe -np "$ranks" "$mpi_cli" extract "$raw" -o "$out" \
          --iso "$iso" $mode -q --memory-limit "$limit" --stats "$stats")
      same=$(cmp -s "$ref" "$out" && echo yes || echo NO)
      per=$(jq -r '[.mpi.per_rank[] as $r | (.mpi.per_rank | map(.estimated_cost) | add) as $c |
                   "\($r.bricks) / \($r.estimated_cost / $c * 100 | floor)% / \($r.seconds.extract * 100 | round / 100) / \($r.bytes_read / 1048576 | round) / \($r.seam_bytes_sent / 1024 | round) / \($r.max_rss_bytes / 1048576 | round)"] | join("; ")' "$stats")
      echo "| $n | $mode | $ranks | $s | $same | $(jq .triangles "$stats") | $per | $(jq '.mpi.load_balance * 100 | round / 100' "$stats") |"
      rm -f "$out"
    done
    rm -f "$ref"
  done
done
