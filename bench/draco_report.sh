#!/usr/bin/env bash
# Draco (.drc) against binary PLY on the paper's four datasets: file size and write time
# through eg::write_mesh, at several position bits; and Draco's two connectivity codings
# (Edgebreaker, which we write, and sequential) measured with Debian's draco_encoder on
# the same mesh. See bench/results/draco.md.
#
# Usage: bench/draco_report.sh BUILD_DIR
#   BUILD_DIR holds the edgegroups CLI and bench/draco_size
#   (cmake --build BUILD_DIR --target edgegroups_cli draco_size).
# Environment (all optional):
#   EG_DATA_DIR  folder of the volumes (default: ../shared/data beside the repo, then
#                /work/shared/data)
#   RUNS         timed writes per format; the median is reported (default 3)
#   BITS         Draco position bits (default "16 12")
#   ONLY         run only the datasets whose label contains this string
# Prints a Markdown table on stdout; progress goes to stderr.
#
# Each mesh is extracted once in the default quality mode (`extract DATA --iso V`, no
# normals) to binary PLY; draco_size reads it back and times write_mesh to .ply and to
# .drc (the whole write: conversion, encoding, temporary file, fsync, rename). The
# sequential/Edgebreaker columns come from `draco_encoder -qp 16 -qn -1 -cl 0` (speed 10:
# sequential) and `-cl 5` (speed 5, what eg::write_mesh uses: Edgebreaker); their time is
# the tool's whole run, PLY parsing included.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(dirname "$here")
if [ $# -ne 1 ]; then
  echo "usage: $0 BUILD_DIR" >&2
  exit 2
fi
build=$(cd "$1" && pwd)
. "$here/lib.sh"
bench_require_cli "$build"
sizer=$build/bench/draco_size
[ -x "$sizer" ] || { echo "error: $sizer not found (cmake --build $build --target draco_size)" >&2; exit 1; }
data=$(bench_data_dir "$repo")
if [ -z "$data" ]; then
  echo "error: no data folder (set EG_DATA_DIR)" >&2
  exit 1
fi
RUNS=${RUNS:-3}
BITS=${BITS:-"16 12"}
ONLY=${ONLY:-}
encoder=$(command -v draco_encoder || true)
[ -n "$encoder" ] || echo "draco_encoder not installed (Debian package draco): no sequential column" >&2

tmp=$(mktemp -d /tmp/draco_report.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

# label | file | isovalue | spacing
cases=(
  "Silicium|silicium_98x34x34_uint8.raw.gz|140.5|1 1 1"
  "Engine|engine_256x256x128_uint8.raw.gz|49.5|1 1 1"
  "Bonsai|bonsai_256x256x256_uint8.raw.gz|49.5|1 1 1"
  "Lobster|lobster_301x324x56_uint8.raw.gz|30.5|1 1 1.4"
)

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

echo "load before: $(uptime)" >&2
header="| dataset | triangles | PLY MiB (write s) | PLY via mesh_file_sink s |"
rule="|---|---:|---:|---:|"
for b in $BITS; do
  header+=" .drc $b bits MiB (write s) | ratio | bbox error |"
  rule+="---:|---:|---:|"
done
[ -z "$encoder" ] || { header+=" draco_encoder 16 bits: sequential MiB (s) | Edgebreaker MiB (s) |"; rule+="---:|---:|"; }
rows=()
for c in "${cases[@]}"; do
  IFS='|' read -r label file iso spacing <<<"$c"
  [ -z "$ONLY" ] || [[ "$label" == *"$ONLY"* ]] || continue
  [ -f "$data/$file" ] || { echo "skipping $label: $data/$file not found" >&2; continue; }
  echo "$label: extracting" >&2
  mkdir -p "$tmp/$label"
  # shellcheck disable=SC2086  # spacing is three words
  "$cli" extract "$data/$file" --iso "$iso" --spacing $spacing -q -o "$tmp/$label/extracted.ply"
  echo "$label: timing writes" >&2
  # shellcheck disable=SC2086  # BITS is a list
  "$sizer" "$tmp/$label/extracted.ply" "$tmp/$label" "$RUNS" $BITS >"$tmp/$label/sizes.tsv"
  triangles=$(awk -F'\t' '$1 == "mesh" {print $3 + 0}' "$tmp/$label/sizes.tsv")
  read -r ply_bytes ply_s < <(awk -F'\t' '$1 == "ply" {print $2, $3}' "$tmp/$label/sizes.tsv")
  sink_s=$(awk -F'\t' '$1 == "ply-sink" {print $3}' "$tmp/$label/sizes.tsv")
  row="| $label | $triangles | $(mib "$ply_bytes") ($ply_s) | $sink_s |"
  for b in $BITS; do
    read -r bytes s err < <(awk -F'\t' -v f="drc$b" '$1 == f {print $2, $3, $5}' "$tmp/$label/sizes.tsv")
    row+=" $(mib "$bytes") ($s) | $(awk -v a="$ply_bytes" -v b="$bytes" 'BEGIN {printf "%.1f×", a / b}') | $err |"
  done
  if [ -n "$encoder" ]; then
    echo "$label: draco_encoder" >&2
    read -r seq_bytes seq_s seq_method < <(encode "$tmp/$label/extracted.ply" 0)
    read -r eb_bytes eb_s eb_method < <(encode "$tmp/$label/extracted.ply" 5)
    row+=" $(mib "$seq_bytes") ($seq_s, $seq_method) | $(mib "$eb_bytes") ($eb_s, $eb_method) |"
  fi
  rows+=("$row")
done
echo "load after: $(uptime)" >&2

echo "$header"
echo "$rule"
for r in "${rows[@]}"; do echo "$r"; done
