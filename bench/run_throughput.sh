#!/usr/bin/env bash
# Throughput of eg::extract vs VTK's vtkFlyingEdges3D (bench/README.md).
#
# Usage: bench/run_throughput.sh BUILD_DIR
#   BUILD_DIR holds bench/eg_throughput and (when VTK was found) bench/vtk_throughput.
# Environment (all optional):
#   EG_DATA_DIR  folder of the paper volumes (default: ../shared/data beside the repo,
#                then /work/shared/data); the file cases are skipped when it is absent
#   REPEAT       extractions per process (default 5: 1 cold + 4 warm)
#   MIN_TIME     ... and more, until this many seconds of extraction (default 1; at
#                most 1000 runs), so that small volumes get enough warm runs
#   THREADS      thread counts to run (default "1 2")
#   SIZES        synthetic cube sizes (default "256 512")
#   FIELDS       synthetic fields (default "sphere gyroid")
#   ONLY         run only cases whose name contains this string
#   ROUNDS       passes over all cases (default 1); the table keeps each row's best
#                round, which helps on a shared, loaded machine
#   MODES        allocator modes (default "default warmheap"):
#                  default   glibc malloc as shipped
#                  warmheap  GLIBC_TUNABLES=$WARMHEAP_TUNABLES for both engines: freed
#                            memory stays mapped, so warm runs take no page faults and
#                            compare the kernels alone (bench/README.md)
# Writes bench/results/throughput.json (one JSON line per run) and
# bench/results/throughput.md (the table), and prints the table.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(dirname "$here")
if [ $# -ne 1 ]; then
  echo "usage: $0 BUILD_DIR" >&2
  exit 2
fi
build=$(cd "$1" && pwd)
eg_bin=$build/bench/eg_throughput
vtk_bin=$build/bench/vtk_throughput
REPEAT=${REPEAT:-5}
MIN_TIME=${MIN_TIME:-1}
THREADS=${THREADS:-"1 2"}
SIZES=${SIZES:-"256 512"}
FIELDS=${FIELDS:-"sphere gyroid"}
ONLY=${ONLY:-}
ROUNDS=${ROUNDS:-1}
MODES=${MODES:-"default warmheap"}
WARMHEAP_TUNABLES=glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=1099511627776
round=1
mode=default

if [ ! -x "$eg_bin" ]; then
  echo "error: $eg_bin not found (build it: cmake --build $build --target eg_throughput)" >&2
  exit 1
fi
have_vtk=1
if [ ! -x "$vtk_bin" ]; then
  have_vtk=0
  echo "note: $vtk_bin not found (VTK missing at configure time?): running our engine only" >&2
fi

# Peak memory comes from GNU time (package "time"), not the shell keyword.
if [ ! -x /usr/bin/time ]; then
  if [ "$(id -u)" -eq 0 ]; then
    echo "installing package time (for /usr/bin/time -v)"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends time >/dev/null
  else
    echo "error: /usr/bin/time missing (sudo apt-get install time)" >&2
    exit 1
  fi
fi

. "$here/lib.sh"
data=$(bench_data_dir "$repo")

# name|arguments (word-split on purpose: no spaces in paths are expected here)
cases=()
add_file_case() {  # NAME ISO [SPACING]
  local f="$data/$1.raw.gz"
  if [ ! -f "$f" ]; then
    echo "skip $1: $f not found"
    return
  fi
  cases+=("$1|--file $f --iso $2${3:+ --spacing $3}")
}
if [ -n "$data" ]; then
  add_file_case silicium_98x34x34_uint8 140.5
  add_file_case engine_256x256x128_uint8 49.5
  add_file_case bonsai_256x256x256_uint8 49.5
  add_file_case lobster_301x324x56_uint8 30.5 1,1,1.4
else
  echo "skip the paper volumes: no data folder (set EG_DATA_DIR, or put them in ../shared/data)"
fi
for s in $SIZES; do
  for f in $FIELDS; do
    cases+=("${f}_${s}x${s}x${s}_float32|--synthetic $f --size $s --iso 0")
  done
done

mkdir -p "$here/results"
json=$here/results/throughput.json
table=$here/results/throughput.md
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
: >"$tmp/all.json"

run_one() {  # ENGINE BIN NAME THREADS ARGS...
  local engine=$1 bin=$2 name=$3 threads=$4
  shift 4
  local status=0
  local tunables=${GLIBC_TUNABLES:-}
  if [ "$mode" = warmheap ]; then tunables=$WARMHEAP_TUNABLES; fi
  GLIBC_TUNABLES=$tunables /usr/bin/time -v -o "$tmp/time.txt" \
    "$bin" "$@" --threads "$threads" --repeat "$REPEAT" --min-time "$MIN_TIME" >"$tmp/out.json" 2>"$tmp/err.txt" ||
    status=$?
  local rss
  rss=$(awk -F': *' '/Maximum resident set size/ {print $2}' "$tmp/time.txt")
  local line
  line=$(tail -n 1 "$tmp/out.json" 2>/dev/null || true)
  if [ "$status" -ne 0 ] || [ "${line:0:1}" != "{" ]; then
    local why
    why=$(tr '\n"' '  ' <"$tmp/err.txt" | tr -d "\\\\" | cut -c1-300)
    echo "  $engine $name threads=$threads FAILED (exit $status): $why" >&2
    line="{\"engine\": \"$engine\", \"volume\": \"$name\", \"threads\": $threads, \"error\": \"exit $status: $why\"}"
  fi
  line="${line%\}}, \"peak_rss_kb\": ${rss:-null}, \"malloc\": \"$mode\", \"round\": $round}"
  echo "$line" >>"$tmp/all.json"
  echo "  $line"
}

started=$(date -u +%Y-%m-%dT%H:%M:%SZ)
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
echo "throughput: $(nproc) cores, load $load_before, repeat $REPEAT, min-time $MIN_TIME s, threads $THREADS, modes $MODES, rounds $ROUNDS"
for round in $(seq 1 "$ROUNDS"); do
  for c in "${cases[@]}"; do
    name=${c%%|*}
    args=${c#*|}
    if [ -n "$ONLY" ] && [[ $name != *"$ONLY"* ]]; then continue; fi
    for mode in $MODES; do
      for t in $THREADS; do
        echo "== $name threads=$t malloc=$mode"
        # shellcheck disable=SC2086
        run_one edgegroups "$eg_bin" "$name" "$t" $args
        if [ "$have_vtk" -eq 1 ]; then
          # shellcheck disable=SC2086
          run_one vtkFlyingEdges3D "$vtk_bin" "$name" "$t" $args
        fi
      done
    done
    if [ "$have_vtk" -eq 1 ] && [ "$round" -eq 1 ]; then
      # Count check (not timed): VTK on the complemented volume must give exactly our
      # triangles (bench/README.md, "Triangle counts").
      echo "== $name count check: VTK on the complemented volume"
      mode=default
      # shellcheck disable=SC2086
      REPEAT=1 MIN_TIME=0 run_one vtkFlyingEdges3D "$vtk_bin" "$name" 1 $args --complement
    fi
  done
done
load_after=$(cut -d' ' -f1-3 /proc/loadavg)
cp "$tmp/all.json" "$json"

# The tables: per allocator mode, one row per (volume, threads) in run order; each cell
# from the best round.
awk -v started="$started" -v load_before="$load_before" -v load_after="$load_after" \
    -v repeat="$REPEAT" -v min_time="$MIN_TIME" -v rounds="$ROUNDS" -v modes="$MODES" -v tunables="$WARMHEAP_TUNABLES" '
function str(line, key,   m) {
  if (!match(line, "\"" key "\": \"[^\"]*\"")) return ""
  m = substr(line, RSTART, RLENGTH); sub("^\"" key "\": \"", "", m); sub("\"$", "", m); return m
}
function num(line, key,   m) {
  if (!match(line, "\"" key "\": [-0-9.eE+]+")) return ""
  m = substr(line, RSTART, RLENGTH); sub("^\"" key "\": ", "", m); return m
}
function keep_max(arr, k, x) { if (!(k in arr) || x > arr[k]) arr[k] = x }
function keep_min(arr, k, x) { if (!(k in arr) || x < arr[k]) arr[k] = x }
function mb(k) { return (k in rss) ? sprintf("%.0f", rss[k] / 1024) : "-" }
{
  e = str($0, "engine"); v = str($0, "volume"); t = num($0, "threads"); md = str($0, "malloc")
  side = (e == "edgegroups") ? "eg" : "vtk"
  if ($0 ~ /"complemented": true/) {
    if (str($0, "error") == "") { chk[v] = num($0, "triangles"); chkv[v] = num($0, "vertices") }
    next
  }
  row = v SUBSEP t
  if (!(row in seen)) { seen[row] = 1; order[++n] = row; vol[row] = v; thr[row] = t }
  k = md SUBSEP row SUBSEP side
  if (str($0, "error") != "") { err[k] = 1; next }
  keep_max(mv, k, num($0, "mvoxels_per_second") + 0)
  keep_min(cpu, k, num($0, "cpu_seconds_best") + 0)
  keep_min(cold, k, num($0, "seconds_cold") + 0)
  keep_max(rss, k, num($0, "peak_rss_kb") + 0)
  tri[k] = num($0, "triangles"); vert[k] = num($0, "vertices")
  if (side == "vtk") backend = str($0, "smp_backend")
}
function table(md,   i, row, ke, kv, a, b, ratio, tris, bad, met, rows, misses, withvtk) {
  print "| volume | threads | ours Mvox/s | VTK Mvox/s | ratio | ours peak MB | VTK peak MB | triangles (ours/VTK) |"
  print "|---|---|---|---|---|---|---|---|"
  met = 0; rows = 0; misses = ""
  for (i = 1; i <= n; i++) {
    row = order[i]; ke = md SUBSEP row SUBSEP "eg"; kv = md SUBSEP row SUBSEP "vtk"
    if (!(ke in mv) && !(ke in err) && !(kv in mv) && !(kv in err)) continue
    a = (ke in err) ? "error" : ((ke in mv) ? mv[ke] : "-")
    b = (kv in err) ? "error" : ((kv in mv) ? mv[kv] : "-")
    ratio = (a + 0 > 0 && b + 0 > 0) ? sprintf("%.2f", a / b) : "-"
    tris = ((ke in tri) ? tri[ke] : "-") " / " ((kv in tri) ? tri[kv] : "-")
    if ((ke in tri) && (kv in tri)) {
      bad = 0
      if (vert[ke] != vert[kv]) { tris = tris " (vertices " vert[ke] " / " vert[kv] ")"; bad = 1 }
      if (tri[ke] != tri[kv]) { tris = tris " [1]"; differ[row] = 1 }
      if (vol[row] in chk) {
        if (chk[vol[row]] != tri[ke] || chkv[vol[row]] != vert[ke]) {
          tris = tris " (complement check " chk[vol[row]] ")"; bad = 1
        }
        checked[row] = 1
      } else if (tri[ke] != tri[kv]) bad = 1
      if (bad) { tris = tris " **MISMATCH**"; mismatch[row] = 1 }
    }
    printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", vol[row], thr[row], a, b, ratio, mb(ke), mb(kv), tris
    rows++
    if ((kv in mv) || (kv in err)) withvtk = 1
    if (ratio != "-" && a / b >= 1.3 && rss[ke] <= rss[kv]) met++
    else misses = misses (misses == "" ? "" : ", ") vol[row] "@" thr[row]
  }
  print ""
  if (!withvtk) { print "VTK was not run: the target is not evaluated."; return }
  printf "Target (ours >= 1.3x VTK, peak memory no higher): met on %d of %d rows", met, rows
  if (misses != "") printf "; missed: %s", misses
  print "."
}
END {
  nm = split(modes, mlist, " ")
  for (j = 1; j <= nm; j++) {
    md = mlist[j]
    print ""
    if (md == "default") print "### Allocator as shipped (glibc malloc defaults)"
    else if (md == "warmheap") print "### Warm heap (GLIBC_TUNABLES=" tunables ")"
    else print "### Allocator mode " md
    print ""
    table(md)
  }
  nmis = 0; nchk = 0; ndiff = 0
  for (r in mismatch) nmis++
  for (r in checked) nchk++
  for (r in differ) ndiff++
  print ""
  printf "Count check: %d rows with a mismatch (**MISMATCH**). Vertices must be equal, and VTK on the complemented volume must give exactly our triangle count (checked on %d rows). VTK SMP backend: %s.\n", nmis, nchk, (backend == "" ? "-" : backend)
  if (ndiff > 0) printf "[1] Triangle counts differ on %d rows, only in ambiguous cells: VTK applies the same classic table with the opposite case-bit sense (bit = above; ours and Bourke: bit = below), so ambiguous faces are resolved the other way.\n", ndiff
  printf "Run %s; per process %s runs or more until %s s of extraction (Mvox/s from the best warm run); %s round(s) (best round per cell); load average %s before, %s after.\n", started, repeat, min_time, rounds, load_before, load_after

  print ""
  print "First (cold) run of a process, and CPU seconds (user + sys) of the best warm run at 1 thread (CPU time is less sensitive to other load than wall time):"
  print ""
  hdr = "| volume | cold s ours / VTK (default) |"; sep = "|---|---|"
  for (j = 1; j <= nm; j++) { hdr = hdr " CPU s ours / VTK (" mlist[j] ") | ratio |"; sep = sep "---|---|" }
  print hdr; print sep
  for (i = 1; i <= n; i++) {
    row = order[i]
    if (thr[row] != 1) continue
    ke = "default" SUBSEP row SUBSEP "eg"; kv = "default" SUBSEP row SUBSEP "vtk"
    line = "| " vol[row] " | " ((ke in cold) && (kv in cold) ? sprintf("%.4f / %.4f (%.2f)", cold[ke], cold[kv], cold[ke] > 0 ? cold[kv] / cold[ke] : 0) : "-") " |"
    for (j = 1; j <= nm; j++) {
      ke = mlist[j] SUBSEP row SUBSEP "eg"; kv = mlist[j] SUBSEP row SUBSEP "vtk"
      if ((ke in cpu) && (kv in cpu) && cpu[ke] > 0) line = line sprintf(" %.4f / %.4f | %.2f |", cpu[ke], cpu[kv], cpu[kv] / cpu[ke])
      else line = line " - | - |"
    }
    print line
  }
}' "$json" >"$table"

echo
cat "$table"
echo
echo "wrote $json and $table"
