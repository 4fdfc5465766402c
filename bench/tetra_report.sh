#!/usr/bin/env bash
# Marching Tetrahedra (Kuhn and BCC lattices) against Marching Cubes with each table, on
# the paper's four datasets: worst radius ratio, 1st percentile, count
# of q < 0.1, triangles and throughput. See bench/results/tetrahedra.md.
#
# Usage: bench/tetra_report.sh [BUILD_DIR]          (default: build)
#   BUILD_DIR holds the edgegroups CLI (cmake --build BUILD_DIR --target edgegroups_cli).
# Environment (all optional):
#   EG_DATA_DIR  folder of the volumes (bench/lib.sh)
#   RUNS         timed extractions per (dataset, configuration, thread count); the median
#                is reported (default 3)
#   THREADS      thread counts to time (default "1 2")
#   CONFIGS      configurations, each "label:extract options" separated by ";" (default:
#                the plain cube with each table, plain kuhn and bcc, then the three best
#                of those with the paper's displacement --displace 0.3)
#   ONLY         run only the datasets whose name or label contains this string
#   NO_TIMING=1  skip the timed runs (the quality columns are deterministic)
# Datasets: the "paper" set of bench/datasets.tsv. Prints a Markdown table on stdout;
# progress goes to stderr.
#
# Each quality row comes from one `edgegroups extract ... --stats` run (all threads). Mvox/s
# is the CLI's "timing.mvoxels_per_second": eg::extract alone (no reading, statistics or
# writing), voxels of the whole volume per second. Timed runs go round robin over the
# configurations so that a change in machine load hits all of them alike.
. "$(dirname "$0")/lib.sh"
bench_build "${1:-}"
bench_require_cli
bench_require_data
CONFIGS=${CONFIGS:-"cube classic:--cell cube --plain --table classic;\
cube edgegroup:--cell cube --plain --table edgegroup;\
cube dynamic:--cell cube --plain --table dynamic;\
kuhn:--cell kuhn --plain;\
bcc:--cell bcc --plain;\
cube dynamic + displace:--cell cube --plain --table dynamic --displace 0.3;\
kuhn + displace:--cell kuhn --plain --displace 0.3;\
bcc + displace:--cell bcc --plain --displace 0.3"}
IFS=';' read -r -a configs <<<"$CONFIGS"
sweep_names=()
sweep_options=()
for config in "${configs[@]}"; do
  sweep_names+=("${config%%:*}")
  sweep_options+=("${config#*:}")
done

bench_cases paper

echo "load before: $(bench_load)" >&2
rows=()
for c in "${cases[@]}"; do
  IFS=$'\t' read -r _ _ file _ iso spacing label <<<"$c"
  bench_sweep "$label" "$file" "$iso" "$spacing"
  for i in "${!sweep_names[@]}"; do
    s=$tmp/sweep.$i.stats.json
    IFS=$'\t' read -r tri qmin p01 below mean watertight < <(jq -r '[.triangles, .quality.min, .quality.p01,
        .quality.below_0_1, .quality.mean, (.topology.boundary_edges == 0 and .topology.nonmanifold_edges == 0)] | @tsv' "$s")
    rows+=("$(printf '| %s | %s | %s | %.4f | %.4f | %s | %.3f | %.3f%% | %s | %s |' "$label" "${sweep_names[$i]}" "$tri" \
      "$qmin" "$p01" "$below" "$mean" "$(echo "$below $tri" | awk '{printf "%.3f", $2 ? 100 * $1 / $2 : 0}')" \
      "$watertight" "$(bench_sweep_speeds "$i")")")
  done
done
echo "load after: $(bench_load)" >&2

echo "| dataset | cells | triangles | min q | p01 | q < 0.1 | mean q | q < 0.1 share | closed | Mvox/s, ${THREADS// / \/ } thr. |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---|---:|"
for r in "${rows[@]}"; do echo "$r"; done
