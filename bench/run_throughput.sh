#!/usr/bin/env bash
# Throughput of eg::extract in each of our modes against VTK's vtkFlyingEdges3D and
# OpenVDB's volumeToMesh (bench/README.md): Mvox/s best and median, ratio to Flying Edges,
# peak RSS per process, and for our modes the worst radius ratio and the repair pass's
# share of the time.
#
# Usage: bench/run_throughput.sh [BUILD_DIR]        (default: build)
#   BUILD_DIR holds bench/eg_throughput, and bench/vtk_throughput (when VTK was found) and
#   bench/vdb_throughput for the peers; BUILD_DIR/edgegroups (the CLI), when built,
#   cross-checks the worst radius ratio on the file volumes.
# Cases: the "paper" and "synthetic" sets of bench/datasets.tsv. Environment (all optional):
#   EG_DATA_DIR  folder of the paper volumes (bench/lib.sh); without it only the
#                synthetic fields run
#   REPEAT       extractions per process (default 5: 1 cold + 4 warm)
#   MIN_TIME     ... and more, until this many seconds of extraction (default 1; at
#                most 1000 runs), so that small volumes get enough warm runs
#   THREADS      thread counts to run (default "1 2")
#   SIZES        synthetic cube sizes (default: each field's sizes in datasets.tsv:
#                sphere and gyroid 256 512, noisy 256); SIZES=512 ONLY=noisy runs noisy 512³
#   FIELDS       synthetic fields (default "sphere gyroid noisy"; " " runs none)
#   ONLY         run only cases whose name, label or file contains this string
#   ROUNDS       passes over all cases (default 3); every cell reports the best and the
#                median round, which helps on a shared, loaded machine
#   MODES        allocator modes (default "default warmheap"):
#                  default   glibc malloc as shipped
#                  warmheap  GLIBC_TUNABLES=$WARMHEAP_TUNABLES for every engine: freed
#                            memory stays mapped, so warm runs take no page faults and
#                            compare the kernels alone (bench/README.md)
#   EXTRACT_MODES  our extraction modes (eg_throughput --mode; default
#                "plain quality quality-repair"): plain MC; quality = the CLI's quality
#                mode with --no-repair; quality-repair (or "default") = quality + the
#                repair pass, the CLI's default
#   PEERS        the peers to run (default "vtk vdb"; either is skipped when not built)
#   OUT          where to write, as a path without extension (default
#                bench/results/throughput): OUT.json (one JSON line per process) and
#                OUT.md (the tables), which is also printed
#
# Per round, the processes of one (case, allocator mode, threads) cell alternate between
# engines (ours plain, Flying Edges, ours quality, volumeToMesh, ours default), in the
# reverse order on even rounds, so that a change of machine load hits every engine alike.
# Each process runs under /usr/bin/time -v for its peak RSS. In round 1 each case also
# gets, untimed: one stats process per (our mode, threads) (eg_throughput --stats: the
# worst radius ratio and the repair pass's time), the CLI's quality.min per our mode (file
# volumes), and the count check (VTK on the complemented volume, see bench/README.md).
. "$(dirname "$0")/lib.sh"
bench_build "${1:-}"
eg_bin=$(bench_tool eg_throughput)
vtk_bin=$build/bench/vtk_throughput
vdb_bin=$build/bench/vdb_throughput
REPEAT=${REPEAT:-5}
MIN_TIME=${MIN_TIME:-1}
FIELDS=${FIELDS:-"sphere gyroid noisy"}
ROUNDS=${ROUNDS:-3}
MODES=${MODES:-"default warmheap"}
EXTRACT_MODES=${EXTRACT_MODES:-"plain quality quality-repair"}
PEERS=${PEERS:-"vtk vdb"}
OUT=${OUT:-$bench_dir/results/throughput}
python=/usr/bin/python3
[ -x "$python" ] || python=$(command -v python3) || bench_die "python3 is needed for the tables"

# The engines of a cell, interleaved: ours (eg:MODE) and the peers in turn.
ours=()
for xm in $EXTRACT_MODES; do
  case $xm in
    plain | quality) ours+=("eg:$xm") ;;
    quality-repair | repair | default) ours+=("eg:quality-repair") ;;
    *) bench_die "unknown extraction mode '$xm' (plain, quality, quality-repair)" ;;
  esac
done
peers=()
for p in $PEERS; do
  case $p in
    vtk) bin=$vtk_bin ;;
    vdb) bin=$vdb_bin ;;
    *) bench_die "unknown peer '$p' (vtk, vdb)" ;;
  esac
  if [ -x "$bin" ]; then peers+=("$p"); else echo "note: $bin not built: no $p column" >&2; fi
done
order=()
for ((i = 0; i < ${#ours[@]} || i < ${#peers[@]}; i++)); do
  [ "$i" -ge "${#ours[@]}" ] || order+=("${ours[$i]}")
  [ "$i" -ge "${#peers[@]}" ] || order+=("${peers[$i]}")
done
have_vtk=0
for p in "${peers[@]}"; do [ "$p" != vtk ] || have_vtk=1; done
cli=
[ ! -x "$build/edgegroups" ] || cli=$build/edgegroups

[ -n "$data" ] || echo "note: no data folder (set EG_DATA_DIR): synthetic fields only" >&2
bench_cases paper synthetic
selected=()
for c in "${cases[@]}"; do
  IFS=$'\t' read -r _ kind _ <<<"$c"
  [ "$kind" = file ] || [[ " $FIELDS " == *" $kind "* ]] || continue
  selected+=("$c")
done
[ "${#selected[@]}" -gt 0 ] || bench_die "no case selected (ONLY=$ONLY SIZES=${SIZES:-} FIELDS=$FIELDS)"

mkdir -p "$(dirname "$OUT")"
: >"$tmp/all.json"
round=1

# run_one ROLE SPEC NAME THREADS MALLOC ARGS...: one process of engine SPEC (eg:MODE,
# vtk, vdb) under /usr/bin/time -v; appends its JSON line, with peak_rss_kb, malloc,
# round and role (timed, stats, check), to all.json.
run_one() {
  local role=$1 spec=$2 name=$3 threads=$4 malloc=$5
  shift 5
  local engine bin extra=() mode=
  case $spec in
    eg:*) engine=edgegroups bin=$eg_bin mode=${spec#eg:} extra=(--mode "$mode") ;;
    vtk) engine=vtkFlyingEdges3D bin=$vtk_bin ;;
    vdb) engine=volumeToMesh bin=$vdb_bin ;;
  esac
  local status=0 line
  bench_time_v "$tmp/time.txt" env "$(bench_malloc_env "$malloc")" "$bin" "$@" "${extra[@]}" --name "$name" \
    --threads "$threads" >"$tmp/out.json" 2>"$tmp/err.txt" || status=$?
  line=$(tail -n 1 "$tmp/out.json" 2>/dev/null || true)
  if [ "$status" -ne 0 ] || [ "${line:0:1}" != "{" ]; then
    local why
    why=$(tr '\n' ' ' <"$tmp/err.txt" | cut -c1-300)
    echo "  $engine $name threads=$threads FAILED (exit $status): $why" >&2
    line=$(jq -nc --arg e "$engine" --arg v "$name" --argjson t "$threads" --arg m "$mode" --arg w "exit $status: $why" \
      '{engine: $e, volume: $v, threads: $t, error: $w} + (if $m == "" then {} else {mode: $m} end)')
  fi
  line=$(jq -c --argjson rss "$(bench_peak_rss_kb "$tmp/time.txt" | grep . || echo null)" --arg malloc "$malloc" \
    --argjson round "$round" --arg role "$role" '. + {peak_rss_kb: $rss, malloc: $malloc, round: $round, role: $role}' <<<"$line")
  echo "$line" >>"$tmp/all.json"
  echo "  $line"
}

# cli_quality NAME FILE ISO SPACING MODE: the CLI's quality.min in our mode MODE, as a
# JSON line (role cli) in all.json.
cli_quality() {
  local flags=()
  case $5 in
    plain) flags=(--plain) ;;
    quality) flags=(--no-repair) ;;
  esac
  # shellcheck disable=SC2086  # spacing is three words
  if "$cli" extract "$data/$2" --iso "$3" --spacing $4 "${flags[@]}" -q -o "$tmp/m.ply" --stats "$tmp/s.json" 2>"$tmp/err.txt"; then
    jq -c --arg v "$1" --arg m "$5" \
      '{engine: "edgegroups_cli", role: "cli", volume: $v, mode: $m, triangles: .triangles, quality_min: .quality.min}' \
      "$tmp/s.json" >>"$tmp/all.json"
  else
    echo "  CLI $1 $5 FAILED: $(tr '\n' ' ' <"$tmp/err.txt" | cut -c1-300)" >&2
  fi
  rm -f "$tmp/m.ply"
}

started=$(date -u +%Y-%m-%dT%H:%M:%SZ)
load_before=$(bench_load)
echo "throughput: $(nproc) cores, load $load_before, repeat $REPEAT, min-time $MIN_TIME s, threads $THREADS, allocator modes $MODES, engines ${order[*]}, rounds $ROUNDS"
for round in $(seq 1 "$ROUNDS"); do
  sequence=("${order[@]}")
  if [ $((round % 2)) -eq 0 ]; then
    sequence=()
    for ((i = ${#order[@]} - 1; i >= 0; i--)); do sequence+=("${order[$i]}"); done
  fi
  for c in "${selected[@]}"; do
    IFS=$'\t' read -r name kind source size iso spacing _ <<<"$c"
    if [ "$kind" = file ]; then
      args=(--file "$data/$source" --iso "$iso" --spacing "${spacing// /,}")
    else
      args=(--synthetic "$kind" --size "$size" --iso "$iso" --spacing "${spacing// /,}")
    fi
    for malloc in $MODES; do
      for t in $THREADS; do
        echo "== round $round: $name threads=$t malloc=$malloc"
        for spec in "${sequence[@]}"; do
          run_one timed "$spec" "$name" "$t" "$malloc" "${args[@]}" --repeat "$REPEAT" --min-time "$MIN_TIME"
        done
      done
    done
    [ "$round" -eq 1 ] || continue
    echo "== $name, untimed: stats, CLI quality, count check"
    for spec in "${ours[@]}"; do
      for t in $THREADS; do
        run_one stats "$spec" "$name" "$t" default "${args[@]}" --repeat 2 --min-time 0 --stats
      done
      [ -z "$cli" ] || [ "$kind" != file ] || cli_quality "$name" "$source" "$iso" "$spacing" "${spec#eg:}"
    done
    if [ "$have_vtk" -eq 1 ]; then
      run_one check vtk "$name" 1 default "${args[@]}" --repeat 1 --min-time 0 --complement
    fi
  done
done
load_after=$(bench_load)
cp "$tmp/all.json" "$OUT.json"

commit=$(git -C "$repo" rev-parse --short HEAD 2>/dev/null || echo "?")
git -C "$repo" diff --quiet HEAD -- 2>/dev/null || commit="$commit + uncommitted changes"
"$python" "$bench_dir/throughput_tables.py" "$OUT.json" --started "$started" --commit "$commit" \
  --load-before "$load_before" --load-after "$load_after" --repeat "$REPEAT" --min-time "$MIN_TIME" \
  --rounds "$ROUNDS" --malloc-modes "$MODES" --threads "$THREADS" --warmheap "$WARMHEAP_TUNABLES" >"$OUT.md"
echo
cat "$OUT.md"
echo
echo "wrote $OUT.json and $OUT.md"
