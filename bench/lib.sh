# Shared set-up of the bench/ scripts (sourced, not run): where the paper's volumes are
# and the CLI that a script drives.

# Prints the data folder: $EG_DATA_DIR, else ../shared/data beside the repository, else
# /work/shared/data; prints nothing when none exists.
bench_data_dir() {
  local repo=$1 d
  for d in "${EG_DATA_DIR:-}" "$repo/../shared/data" /work/shared/data; do
    if [ -n "$d" ] && [ -d "$d" ]; then
      (cd "$d" && pwd)
      return
    fi
  done
}

# Sets cli to BUILD/edgegroups, or exits with a message when it is not built; also
# requires jq, which the scripts use to read the stats JSON.
bench_require_cli() {
  cli=$1/edgegroups
  if [ ! -x "$cli" ]; then
    echo "error: $cli not found (build it: cmake --build $1 --target edgegroups_cli)" >&2
    exit 1
  fi
  command -v jq >/dev/null || { echo "error: jq is required (apt-get install jq)" >&2; exit 1; }
}
