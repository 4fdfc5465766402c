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
#   EXTRACT_MODES  our extraction modes (eg_throughput --mode; default
#                "plain quality quality-repair"): plain is the classic-table MC of the
#                first tables; every mode gets a column of the per-mode tables, beside
#                VTK's plain MC (vtkFlyingEdges3D has no other mode)
#   OUT          where to write, as a path without extension (default
#                bench/results/throughput): OUT.json and OUT.md
# Writes bench/results/throughput.json (one JSON line per run) and
# bench/results/throughput.md (the tables), and prints the tables.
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
EXTRACT_MODES=${EXTRACT_MODES:-"plain quality quality-repair"}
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

OUT=${OUT:-$here/results/throughput}
mkdir -p "$(dirname "$OUT")"
json=$OUT.json
table=$OUT.md
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
: >"$tmp/all.json"

run_one() {  # ENGINE BIN NAME THREADS ARGS...
  local engine=$1 bin=$2 name=$3 threads=$4
  shift 4
  local xmode=plain  # our extraction mode (--mode), as "mode" in the JSON line
  if [ "$engine" = edgegroups ]; then
    local a prev=
    for a in "$@"; do [ "$prev" = --mode ] && xmode=$a; prev=$a; done
  fi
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
    line="{\"engine\": \"$engine\", \"volume\": \"$name\", \"threads\": $threads, \"mode\": \"$xmode\", \"error\": \"exit $status: $why\"}"
  fi
  line="${line%\}}, \"peak_rss_kb\": ${rss:-null}, \"malloc\": \"$mode\", \"round\": $round}"
  echo "$line" >>"$tmp/all.json"
  echo "  $line"
}

started=$(date -u +%Y-%m-%dT%H:%M:%SZ)
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
echo "throughput: $(nproc) cores, load $load_before, repeat $REPEAT, min-time $MIN_TIME s, threads $THREADS, modes $MODES, extraction modes $EXTRACT_MODES, rounds $ROUNDS"
for round in $(seq 1 "$ROUNDS"); do
  for c in "${cases[@]}"; do
    name=${c%%|*}
    args=${c#*|}
    if [ -n "$ONLY" ] && [[ $name != *"$ONLY"* ]]; then continue; fi
    for mode in $MODES; do
      for t in $THREADS; do
        echo "== $name threads=$t malloc=$mode"
        for xm in $EXTRACT_MODES; do
          [ "$xm" = plain ] || continue
          # shellcheck disable=SC2086
          run_one edgegroups "$eg_bin" "$name" "$t" $args --mode plain
        done
        if [ "$have_vtk" -eq 1 ]; then
          # shellcheck disable=SC2086
          run_one vtkFlyingEdges3D "$vtk_bin" "$name" "$t" $args
        fi
        for xm in $EXTRACT_MODES; do
          [ "$xm" != plain ] || continue
          # --stats: one more, untimed run reports what the repair pass did
          # shellcheck disable=SC2086
          run_one edgegroups "$eg_bin" "$name" "$t" $args --mode "$xm" --stats
        done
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
    -v repeat="$REPEAT" -v min_time="$MIN_TIME" -v rounds="$ROUNDS" -v modes="$MODES" -v tunables="$WARMHEAP_TUNABLES" \
    -v xmodes="$EXTRACT_MODES" '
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
  xm = str($0, "mode"); if (xm == "" || xm == "repair") xm = (xm == "" ? "plain" : "quality-repair")
  side = (e == "edgegroups") ? (xm == "plain" ? "eg" : "eg_" xm) : "vtk"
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
  if (num($0, "repair_seconds") != "") keep_min(rsec, k, num($0, "repair_seconds") + 0)
  if (num($0, "repair_vertices_changed") != "") rchg[k] = num($0, "repair_vertices_changed")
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

  # Per extraction mode (issue 6 item 5, issue 7 item 5): ours in every mode of
  # EXTRACT_MODES beside VTK (plain MC), goal >= 1.0x.
  nx = split(xmodes, xlist, " ")
  if (nx == 0 || (nx == 1 && xlist[1] == "plain")) exit
  for (j = 1; j <= nm; j++) {
    md = mlist[j]
    print ""
    if (md == "default") print "### Per extraction mode, allocator as shipped: Mvox/s (ratio to VTK FE)"
    else if (md == "warmheap") print "### Per extraction mode, warm heap: Mvox/s (ratio to VTK FE)"
    else print "### Per extraction mode, allocator mode " md ": Mvox/s (ratio to VTK FE)"
    print ""
    hdr = "| volume | threads | VTK FE (plain MC) |"; sep = "|---|---|---|"
    for (x = 1; x <= nx; x++) { hdr = hdr " ours " xlist[x] " |"; sep = sep "---|" }
    hdr = hdr " peak MB VTK / ours " xlist[nx] " |"; sep = sep "---|"
    print hdr; print sep
    for (x = 1; x <= nx; x++) { xmet[x] = 0; xrows[x] = 0; xmiss[x] = "" }
    for (i = 1; i <= n; i++) {
      row = order[i]; kv = md SUBSEP row SUBSEP "vtk"
      b = (kv in err) ? "error" : ((kv in mv) ? mv[kv] : "-")
      line = "| " vol[row] " | " thr[row] " | " b " |"
      any = (kv in mv) || (kv in err)
      for (x = 1; x <= nx; x++) {
        sd = (xlist[x] == "plain") ? "eg" : "eg_" xlist[x]
        ke = md SUBSEP row SUBSEP sd
        if (ke in err) { line = line " error |"; any = 1; continue }
        if (!(ke in mv)) { line = line " - |"; continue }
        any = 1
        a = mv[ke]
        if (b + 0 > 0 && a + 0 > 0) {
          line = line sprintf(" %s (%.2f) |", a, a / b)
          xrows[x]++
          if (a / b >= 1.0) xmet[x]++
          else xmiss[x] = xmiss[x] (xmiss[x] == "" ? "" : ", ") vol[row] "@" thr[row] sprintf(" %.2f", a / b)
        } else line = line " " a " |"
      }
      sd = (xlist[nx] == "plain") ? "eg" : "eg_" xlist[nx]
      line = line " " mb(kv) " / " mb(md SUBSEP row SUBSEP sd) " |"
      if (any) print line
    }
    print ""
    for (x = 1; x <= nx; x++) {
      if (xrows[x] == 0) continue
      printf "Goal (ours %s >= 1.0x VTK FE): met on %d of %d rows", xlist[x], xmet[x], xrows[x]
      if (xmiss[x] != "") printf "; missed: %s", xmiss[x]
      print "."
    }
  }
  print ""
  print "Per extraction mode at 1 thread: first (cold) run with the shipped allocator, CPU seconds (user + sys) of the best warm run with the warm heap (or the first allocator mode run), and the own time of the repair pass (one untimed run with stats):"
  print ""
  cm = "warmheap"; found = 0
  for (j = 1; j <= nm; j++) if (mlist[j] == cm) found = 1
  if (!found) cm = mlist[1]
  hdr = "| volume | cold s VTK |"; sep = "|---|---|"
  for (x = 1; x <= nx; x++) { hdr = hdr " cold s " xlist[x] " |"; sep = sep "---|" }
  hdr = hdr " CPU s VTK (" cm ") |"; sep = sep "---|"
  for (x = 1; x <= nx; x++) { hdr = hdr " CPU s " xlist[x] " |"; sep = sep "---|" }
  hdr = hdr " repair s / vertices changed |"; sep = sep "---|"
  print hdr; print sep
  for (i = 1; i <= n; i++) {
    row = order[i]
    if (thr[row] != 1) continue
    kv = "default" SUBSEP row SUBSEP "vtk"
    line = "| " vol[row] " | " ((kv in cold) ? sprintf("%.4f", cold[kv]) : "-") " |"
    for (x = 1; x <= nx; x++) {
      ke = "default" SUBSEP row SUBSEP ((xlist[x] == "plain") ? "eg" : "eg_" xlist[x])
      line = line " " ((ke in cold) ? sprintf("%.4f", cold[ke]) : "-") " |"
    }
    kv = cm SUBSEP row SUBSEP "vtk"
    line = line " " ((kv in cpu) ? sprintf("%.4f", cpu[kv]) : "-") " |"
    rk = ""
    for (x = 1; x <= nx; x++) {
      ke = cm SUBSEP row SUBSEP ((xlist[x] == "plain") ? "eg" : "eg_" xlist[x])
      line = line " " ((ke in cpu) ? sprintf("%.4f", cpu[ke]) : "-") " |"
      if (ke in rsec && (ke in rchg) && rchg[ke] > 0) rk = ke
    }
    line = line " " ((rk != "") ? sprintf("%.4f / %s", rsec[rk], rchg[rk]) : "-") " |"
    print line
  }
}' "$json" >"$table"

echo
cat "$table"
echo
echo "wrote $json and $table"
