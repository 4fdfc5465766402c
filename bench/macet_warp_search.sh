#!/usr/bin/env bash
# Macet as a grid-point warp (--macet warp, engine/macet_warp.h): the search over its two
# constants that chose the library's defaults, and the paper's Table 2 Macet and
# Macet+Displ columns (both tables) reproduced with them, beside the paper's figures.
#
# Usage: bench/macet_warp_search.sh [BUILD_DIR]       (default: build)
#   EG_DATA_DIR  folder of the volumes (bench/lib.sh)
#   DISTANCES    trigger distances D searched, cells (--macet-distance; default 0.30 ... 0.50)
#   FRACTIONS    fractions F of the deficit moved (--macet-strength; default 0.3 ... 0.7)
#   OUT          the report (default bench/results/macet_warp.md)
# Datasets: the "tables" set of bench/datasets.tsv. The search scores a (D, F) by the
# smallest ratio to the paper over the 16 figures on the four volumes at unit spacing
# (the paper's MC+Displ figures fit unit spacing for Lobster, bench/results/paper_tables.md);
# Lobster at its true spacing 1,1,1.4 is reported beside them. Every column runs with
# --plain (classic or the paper's modified table, no repair) plus --macet warp, and
# --displace 0.3 for "+Displ". The choice, the paper's trade-off between triangle quality and
# fidelity: of the points with all 16 figures at or above the paper's, the one whose mesh stays
# nearest the isosurface (the smallest mean, over the 16 runs, of the largest |value - iso| of
# the trilinear interpolant on the triangles); with none there, the best smallest ratio.
. "$(dirname "$0")/lib.sh"
bench_build "${1:-}"
bench_require_cli
bench_require_data
bench_cases tables
DISTANCES=${DISTANCES:-"0.30 0.35 0.40 0.45 0.50"}
FRACTIONS=${FRACTIONS:-"0.3 0.4 0.5 0.6 0.7"}
out=${OUT:-$repo/bench/results/macet_warp.md}

# column label | table | flags | index of the paper's figure in table2_* (MC Macet MC+D Macet+D)
columns=(
  "classic Macet|classic||1"
  "classic Macet+Displ|classic|--displace 0.3|3"
  "modified Macet|edgegroup||1"
  "modified Macet+Displ|edgegroup|--displace 0.3|3"
)

run() {  # file iso spacing table flags distance fraction -> "worst_q isomin isomax"
  # shellcheck disable=SC2086  # spacing and flags are several words
  "$cli" extract "$data/$1" -o "$tmp/m.ply" --iso "$2" --spacing $3 --plain --table "$4" $5 \
    --macet warp --macet-distance "$6" --macet-strength "$7" -q --stats "$tmp/s.json"
  jq -r '"\(.quality.min) \(.isovalue_error.min) \(.isovalue_error.max)"' "$tmp/s.json"
}

paper_figure() {  # file table index -> the paper's figure
  local original modified
  IFS=$'\t' read -r original modified _ _ < <(bench_paper_figures "$1")
  local -a p
  read -r -a p <<<"$([ "$2" = edgegroup ] && echo "$modified" || echo "$original")"
  echo "${p[$3]}"
}

start=$(date +%s)
# 1. The search: one line per (D, F, dataset, column): D F name column q ratio |error|.
: >"$tmp/grid.tsv"
for d in $DISTANCES; do
  for f in $FRACTIONS; do
    echo "search: D $d, F $f" >&2
    for row in "${cases[@]}"; do
      IFS=$'\t' read -r name _ file _ iso spacing _ <<<"$row"
      [ "$spacing" = "1 1 1" ] || continue
      for c in "${columns[@]}"; do
        IFS='|' read -r label table flags index <<<"$c"
        read -r q lo hi <<<"$(run "$file" "$iso" "$spacing" "$table" "$flags" "$d" "$f")"
        paper=$(paper_figure "$file" "$table" "$index")
        awk -v OFS='\t' -v d="$d" -v f="$f" -v n="$name" -v l="$label" -v q="$q" -v p="$paper" -v lo="$lo" -v hi="$hi" \
          'BEGIN { e = (-lo > hi ? -lo : hi); print d, f, n, l, q, q / p, e }' >>"$tmp/grid.tsv"
      done
    done
  done
done

# Per (D, F): the smallest ratio, the figures at >= 0.85x and >= 1x, their count, the mean |error|.
awk -F'\t' '{ k = $1 "\t" $2; if (!(k in lo) || $6 < lo[k]) lo[k] = $6; n[k]++; a[k] += ($6 >= 0.85); b[k] += ($6 >= 1); e[k] += $7 }
  END { for (k in lo) printf "%s\t%.4f\t%d\t%d\t%d\t%.2f\n", k, lo[k], a[k], b[k], n[k], e[k] / n[k] }' "$tmp/grid.tsv" |
  sort -g >"$tmp/score.tsv"
# The choice (see the header).
read -r chosen_d chosen_f < <(awk -F'\t' '
  $5 == $6 && (!found || $7 < best_e) { found = 1; best_e = $7; d = $1; f = $2 }
  !found && $3 > best_r { best_r = $3; rd = $1; rf = $2 }
  END { if (found) print d, f; else print rd, rf }' "$tmp/score.tsv")

# 2. Table 2's Macet columns at the chosen point, every case (Lobster at both spacings).
: >"$tmp/final.tsv"
for row in "${cases[@]}"; do
  IFS=$'\t' read -r name _ file _ iso spacing label <<<"$row"
  echo "tables: $label" >&2
  for c in "${columns[@]}"; do
    IFS='|' read -r clabel table flags index <<<"$c"
    read -r q lo hi <<<"$(run "$file" "$iso" "$spacing" "$table" "$flags" "$chosen_d" "$chosen_f")"
    paper=$(paper_figure "$file" "$table" "$index")
    printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$label" "$spacing" "$clabel" "$q" "$paper" \
      "$(awk -v q="$q" -v p="$paper" 'BEGIN { print q / p }')" "$lo" "$hi" >>"$tmp/final.tsv"
  done
done
seconds=$(($(date +%s) - start))

mark() {  # ratio -> the ratio with ** at >= 1, * at >= 0.85
  awk -v r="$1" 'BEGIN { printf "%.2fx%s", r, (r >= 1 ? " **" : (r >= 0.85 ? " *" : "")) }'
}

{
  echo "# Macet as a grid-point warp: Table 2's Macet columns"
  echo
  echo "Command: \`bench/macet_warp_search.sh build\` ($(date -u '+%Y-%m-%d %H:%M UTC'), commit" \
       "$(git -C "$repo" rev-parse --short HEAD 2>/dev/null || echo unknown), ${seconds} s on $(nproc) cores)." \
       "Deterministic numbers (worst radius ratio of \`edgegroups extract --plain [--table edgegroup]" \
       "--macet warp [--displace 0.3]\`). The rule is our reconstruction of the paper's \"warping the" \
       "locations of the MC grid\" (docs/macet_warp.md, engine/macet_warp.h). \`**\`: at or above the" \
       "paper's figure; \`*\`: at or above 0.85x of it."
  echo
  echo "## The search"
  echo
  echo "Score of each (D = \`--macet-distance\`, F = \`--macet-strength\`): the smallest ratio to the paper" \
       "over the 16 figures (4 volumes at unit spacing x 4 columns), how many of the 16 are at >= 0.85x" \
       "and >= 1x, and the mean over the 16 runs of the largest |value - iso| of the trilinear interpolant" \
       "on the triangles (fidelity; plain MC: 12-28 by volume). Chosen, the paper's trade-off: of the points with all" \
       "16 figures at or above the paper's, the one nearest the isosurface (smallest mean error):" \
       "**D = $chosen_d, F = $chosen_f** (the library's defaults are D = 0.4, F = 0.5)."
  echo
  printf '| D \\ F |'; for f in $FRACTIONS; do printf ' %s |' "$f"; done; echo
  printf '|---|'; for _ in $FRACTIONS; do printf -- '---|'; done; echo
  for d in $DISTANCES; do
    printf '| %s |' "$d"
    for f in $FRACTIONS; do
      awk -F'\t' -v d="$d" -v f="$f" '$1 == d && $2 == f { printf " %.3f (%d, %d; %.1f) |", $3, $4, $5, $7 }' "$tmp/score.tsv"
    done
    echo
  done
  echo
  echo "Cells: smallest ratio (figures >= 0.85x, figures >= 1x of 16; mean largest |error|)."
  for table in classic modified; do
    echo
    echo "## Table 2, $table table: worst radius ratio at D = $chosen_d, F = $chosen_f, ours (paper, ratio)"
    echo
    echo "| dataset | Macet | Macet+Displ |"
    echo "|---|---|---|"
    while IFS= read -r label; do
      printf '| %s |' "$label"
      for suffix in "Macet" "Macet+Displ"; do
        awk -F'\t' -v l="$label" -v c="$table $suffix" '$1 == l && $3 == c { print $4, $5, $6 }' "$tmp/final.tsv" |
          while read -r q p r; do printf ' %.5f (%s, %s) |' "$q" "$p" "$(mark "$r")"; done
      done
      echo
    done < <(cut -f1 "$tmp/final.tsv" | uniq)
  done
  echo
  echo "## Summary"
  echo
  awk -F'\t' '$2 == "1 1 1" { n++; a += ($6 >= 0.85); b += ($6 >= 1); if (!m || $6 < m) { m = $6; w = $1 ", " $3 } }
    END { printf "At unit spacing: %d of %d figures at >= 0.85x the paper, %d at >= 1x; the smallest ratio %.2fx (%s).\n", a, n, b, m, w }' \
    "$tmp/final.tsv"
  awk -F'\t' '$2 != "1 1 1" { printf "%s%s %.2fx", (n++ ? "; " : "Lobster at spacing 1,1,1.4 (not searched): "), $3, $6 }
    END { if (n) print "." }' "$tmp/final.tsv"
  echo
  echo "## Isovalue error at the chosen point"
  echo
  echo "\`value - iso\` of the trilinear interpolant at 15 points per triangle (min/max; plain MC in" \
       "bench/results/paper_tables.md, Table 3). The warp moves vertices off the plain cut points, so the" \
       "error grows; it is the price of the better triangles."
  echo
  echo "| dataset | classic Macet | classic Macet+Displ | modified Macet | modified Macet+Displ |"
  echo "|---|---|---|---|---|"
  while IFS= read -r label; do
    printf '| %s |' "$label"
    awk -F'\t' -v l="$label" '$1 == l { printf " %.2f/%.2f |", $7, $8 }' "$tmp/final.tsv"
    echo
  done < <(cut -f1 "$tmp/final.tsv" | uniq)
} >"$out"
echo "wrote $out" >&2
