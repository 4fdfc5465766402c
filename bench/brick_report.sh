#!/usr/bin/env bash
# `edgegroups brick` on the data volumes: conversion speed and .vdb sizes for each
# compression. Results: bench/results/brick.md.
#
# Usage: bench/brick_report.sh [BUILD_DIR]         (default: build)
# Environment: EG_DATA_DIR (bench/lib.sh), COMPRESSIONS (default "blosc zip none"),
#   BRICK (default 64), TILE (samples per tile grid, `brick --tile`; default the CLI's),
#   ONLY (datasets whose name or label contains this string).
# Datasets: the "paper" and "more" sets of bench/datasets.tsv (every file once).
# Prints a Markdown table on stdout. MB/s is decompressed voxel bytes per second of the
# whole conversion (gunzip of the .raw.gz input, ranges, tree building, compression,
# writing); ratio is the .vdb size over the raw voxel bytes.
. "$(dirname "$0")/lib.sh"
bench_build "${1:-}"
bench_require_cli
bench_require_data
brick=${BRICK:-64}
tile_args=()
[ -n "${TILE:-}" ] && tile_args=(--tile "$TILE")
bench_cases paper more

echo "| dataset | voxels | compression | tiles | raw MB | vdb MB | ratio | seconds | MB/s |"
echo "|---|---|---|---|---|---|---|---|---|"
for c in "${cases[@]}"; do
  IFS=$'\t' read -r name _ file _ <<<"$c"
  for compression in ${COMPRESSIONS:-blosc zip none}; do
    line=$("$cli" brick "$data/$file" -o "$tmp/$name.vdb" --brick "$brick" "${tile_args[@]}" --compression "$compression")
    # "wrote P: X x Y x Z T (N voxels), B bricks of S, L leaves, T tiles, G tile grids of E, I MB in, O MB out, S s, R MB/s"
    echo "$line" | awk -v name="$name" -v c="$compression" '{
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
    rm -f "$tmp/$name.vdb"
  done
done
