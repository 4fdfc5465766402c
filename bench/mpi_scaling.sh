#!/usr/bin/env bash
# edgegroups-mpi on 1 and 2 ranks of this machine: the synthetic uint8 volumes of N^3
# (bench/gen_gaussian_volume.cpp, the "gauss" row of bench/datasets.tsv) extracted from
# the raw file, plain, quality --no-repair and the default mode (the repair pass), against
# `edgegroups extract` out of core with the same flags. Results and the cluster model:
# bench/results/scaling.md.
#
#   bench/mpi_scaling.sh [BUILD_DIR]       (default: build; SIZES="512 1024", ISO=128,
#                                           RANKS="1 2", LIMIT=512M per rank,
#                                           MODES="--plain --no-repair default")
#
# Per run: wall seconds, whether the file equals the single-process one (cmp), and from
# --stats per rank: bricks, estimated cost, extraction and repair seconds, bytes read
# (its bricks + the repair halo's), seam bytes sent, repair chain bytes received, peak
# RSS, mesh bytes the output path held at once (held_mesh_bytes: the largest piece when a
# .ply streams through the rank's spool, the rank's mesh with the repair pass); balance =
# slowest rank's extraction time / mean, and the same of the ranks' whole times; the
# repair pass's vertices changed.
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

echo "| N | mode | ranks | wall s | same bytes | triangles | repair: vertices changed | per rank: bricks / est. cost share / extract s / repair s / read MiB (+ halo) / seam KiB sent / chain B received / peak RSS MiB / held MiB | balance: extract / whole |"
echo "|---|---|---|---|---|---|---|---|---|"
for n in ${SIZES:-512 1024}; do
  raw=$(bench_gauss_raw "$n")
  [ -f "$raw" ] || "$gen" --size "$n" -o "$raw"
  for mode in ${MODES:---plain --no-repair default}; do
    flag=$mode
    [ "$mode" = default ] && flag=
    ref=$scratch/mpi_ref_${n}.ply
    "$cli" extract "$raw" -o "$ref" --iso "$iso" $flag -q --memory-limit "$limit"  # also warms the page cache
    single=$(wall "$cli" extract "$raw" -o "$ref" --iso "$iso" $flag -q --memory-limit "$limit")
    echo "| $n | $mode | single process | $single | - | - | - | - | - |"
    for ranks in ${RANKS:-1 2}; do
      out=$scratch/mpi_out_${n}.ply
      stats=$tmp/s.json
      s=$(wall mpirun --allow-run-as-root --oversubscribe -np "$ranks" "$mpi_cli" extract "$raw" -o "$out" \
          --iso "$iso" $flag -q --memory-limit "$limit" --stats "$stats")
      same=$(cmp -s "$ref" "$out" && echo yes || echo NO)
      per=$(jq -r '[.mpi.per_rank[] as $r | (.mpi.per_rank | map(.estimated_cost) | add) as $c |
                   "\($r.bricks) / \($r.estimated_cost / $c * 100 | floor)% / \($r.seconds.extract * 100 | round / 100) / \($r.seconds.repair * 100 | round / 100) / \($r.bytes_read / 1048576 | round) (+ \($r.halo_bytes_read / 1048576 | round)) / \($r.seam_bytes_sent / 1024 | round) / \($r.repair_bytes_received) / \($r.max_rss_bytes / 1048576 | round) / \(($r.held_mesh_bytes // 0) / 1048576 * 10 | round / 10)"] | join("; ")' "$stats")
      whole=$(jq '[.mpi.per_rank[].seconds.total] | (max / (add / length)) * 100 | round / 100' "$stats")
      changed=$(jq -r '.repair.vertices_changed // "-"' "$stats")
      echo "| $n | $mode | $ranks | $s | $same | $(jq .triangles "$stats") | $changed | $per | $(jq '.mpi.load_balance * 100 | round / 100' "$stats") / $whole |"
      rm -f "$out"
    done
    rm -f "$ref"
  done
done
