#!/usr/bin/env bash
# Draco (.drc) against binary PLY on the paper's four datasets: file size and write time
# through eg::write_mesh, at several position bits; and Draco's two connectivity codings
# (Edgebreaker, which we write, and sequential) measured with Debian's draco_encoder on
# the same mesh. See bench/results/draco.md.
#
# Usage: bench/draco_report.sh [BUILD_DIR]         (default: build)
#   BUILD_DIR holds the edgegroups CLI and bench/draco_size
#   (cmake --build BUILD_DIR --target edgegroups_cli draco_size).
# Environment (all optional):
#   EG_DATA_DIR  folder of the volumes (bench/lib.sh)
#   RUNS         timed writes per format; the median is reported (default 3)
#   BITS         Draco position bits (default "16 12")
#   ONLY         run only the datasets whose name or label contains this string
# Datasets: the "paper" set of bench/datasets.tsv. Prints a Markdown table on stdout;
# progress goes to stderr.
#
# Each mesh is extracted once in the default quality mode (`extract DATA --iso V`, no
# normals) to binary PLY; draco_size reads it back and times write_mesh to .ply and to
# .drc (the whole write: conversion, encoding, temporary file, fsync, rename). The
# sequential/Edgebreaker columns come from `draco_encoder -qp 16 -qn -1 -cl 0` (speed 10:
# sequential) and `-cl 5` (speed 5, what eg::write_mesh uses: Edgebreaker); their time is
# the tool's whole run, PLY parsing included.
. "$(dirname "$0")/lib.sh"
bench_build "${1:-}"
bench_require_cli
bench_require_data
sizer=$(bench_tool draco_size)
RUNS=${RUNS:-3}
BITS=${BITS:-"16 12"}
encoder=$(command -v draco_encoder || true)
[ -n "$encoder" ] || echo "draco_encoder not installed (Debian package draco): no sequential column" >&2

bench_cases paper

mib() { awk -v b="$1" 'BEGIN {printf "%.2f", b / 1048576}'; }
now() { date +%s.%N; }

# encode PLY CL: prints "bytes seconds method" (method: the header's encoder byte).
encode() {
  local ply=$1 cl=$2 out=$tmp/enc.drc t0 t1
  t0=$(now)
  "$encoder" -i "$ply" -o "$out" -qp 16 -qn -1 -cl "$cl" >/dev/null
  t1=$(now)
  local method
  method=$(od -An -tu1 -j8 -N1 "$out" | tr -d ' ')
  echo "$(stat -c %s "$out") $(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.3f", b - a}') $([ "$method" = 1 ] && echo edgebreaker || echo sequential)"
}

echo "load before: $(bench_load)" >&2
header="| dataset | triangles | PLY MiB (write s) | PLY via mesh_file_sink s |"
rule="|---|---:|---:|---:|"
for b in $BITS; do
  header+=" .drc $b bits MiB (write s) | ratio | bbox error |"
  rule+="---:|---:|---:|"
done
[ -z "$encoder" ] || { header+=" draco_encoder 16 bits: sequential MiB (s) | Edgebreaker MiB (s) |"; rule+="---:|---:|"; }
rows=()
for c in "${cases[@]}"; do
  IFS=$'\t' read -r name _ file _ iso spacing label <<<"$c"
  echo "$label: extracting" >&2
  mkdir -p "$tmp/$name"
  # shellcheck disable=SC2086  # spacing is three words
  "$cli" extract "$data/$file" --iso "$iso" --spacing $spacing -q -o "$tmp/$name/extracted.ply"
  echo "$label: timing writes" >&2
  # shellcheck disable=SC2086  # BITS is a list
  "$sizer" "$tmp/$name/extracted.ply" "$tmp/$name" "$RUNS" $BITS >"$tmp/$name/sizes.tsv"
  triangles=$(awk -F'\t' '$1 == "mesh" {print $3 + 0}' "$tmp/$name/sizes.tsv")
  read -r ply_bytes ply_s < <(awk -F'\t' '$1 == "ply" {print $2, $3}' "$tmp/$name/sizes.tsv")
  sink_s=$(awk -F'\t' '$1 == "ply-sink" {print $3}' "$tmp/$name/sizes.tsv")
  row="| $label | $triangles | $(mib "$ply_bytes") ($ply_s) | $sink_s |"
  for b in $BITS; do
    read -r bytes s err < <(awk -F'\t' -v f="drc$b" '$1 == f {print $2, $3, $5}' "$tmp/$name/sizes.tsv")
    row+=" $(mib "$bytes") ($s) | $(awk -v a="$ply_bytes" -v b="$bytes" 'BEGIN {printf "%.1f×", a / b}') | $err |"
  done
  if [ -n "$encoder" ]; then
    echo "$label: draco_encoder" >&2
    read -r seq_bytes seq_s seq_method < <(encode "$tmp/$name/extracted.ply" 0)
    read -r eb_bytes eb_s eb_method < <(encode "$tmp/$name/extracted.ply" 5)
    row+=" $(mib "$seq_bytes") ($seq_s, $seq_method) | $(mib "$eb_bytes") ($eb_s, $eb_method) |"
  fi
  rows+=("$row")
done
echo "load after: $(bench_load)" >&2

echo "$header"
echo "$rule"
for r in "${rows[@]}"; do echo "$r"; done
