#!/usr/bin/env bash
# `edgegroups brick` on the paper's datasets: conversion speed and .vdb sizes for each
# compression (issue 4, the I/O side). Results: bench/results/brick.md.
#
# Usage: bench/brick_report.sh BUILD_DIR
# Environment: EG_DATA_DIR (the volumes; default ../shared/data beside the repository),
#   COMPRESSIONS (default "blosc zip none"), BRICK (default 64).
# Prints a Markdown table on stdout. MB/s is decompressed voxel bytes per second of the
# whole conversion (gunzip of the .raw.gz input, ranges, tree building, compression,
# writing); ratio is the .vdb size over the raw voxel bytes.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(dirname "$here")
build=$(cd "${1:?usage: bench/brick_report.sh BUILD_DIR}" && pwd)
. "$here/lib.sh"
cli=$build/edgegroups
[ -x "$cli" ] || { echo "error: $cli not found (cmake --build $1 --target edgegroups_cli)" >&2; exit 1; }
data=$(bench_data_dir "$repo")
if [ -z "$data" ] || ! ls "$data"/*.raw.gz >/dev/null 2>&1; then
  echo "no datasets in ${data:-../shared/data}: skipped (set EG_DATA_DIR)" >&2
  exit 0
fi
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
brick=${BRICK:-64}

echo "| dataset | voxels | compression | tiles | raw MB | vdb MB | ratio | seconds | MB/s |"
echo "|---|---|---|---|---|---|---|---|---|"
for input in "$data"/*.raw.gz; do
  name=$(basename "$input" .raw.gz)
  for c in ${COMPRESSIONS:-blosc zip none}; do
    line=$("$cli" brick "$input" -o "$scratch/$name.vdb" --brick "$brick" --compression "$c")
    # "wrote P: X x Y x Z T (N voxels), B bricks of S, L leaves, T tiles, G tile grids of E, I MB in, O MB out, S s, R MB/s"
    echo "$line" | awk -v name="${name%%_*}" -v c="$c" '{
      gsub(/[(),]/, "");
      for (i = 1; i <= NF; ++i) {
        if ($(i) == "voxels") voxels = $(i - 1);
        if ($(i) == "tiles") tiles = $(i - 1);
        if ($(i) == "MB" && $(i + 1) == "in") in_mb = $(i - 1);
        if ($(i) == "MB" && $(i + 1) == "out") out_mb = $(i - 1);
        if ($(i) == "s") secs = $(i - 1);
        if ($(i) == "MB/s") rate = $(i - 1);
      }
      printf "| %s | %s | %s | %s | %s | %s | %.2f | %s | %s |\n", name, voxels, c, tiles, in_mb, out_mb, (in_mb > 0 ? out_mb / in_mb : 0), secs, rate
    }'
    rm -f "$scratch/$name.vdb"
  done
done
