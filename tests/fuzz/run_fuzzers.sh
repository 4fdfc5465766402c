#!/usr/bin/env bash
# Fuzzes each target of a fuzz build (EG_FUZZ=ON) for SECONDS, one after the other,
# starting from tests/fuzz/corpus/<target> plus what earlier runs found (kept in
# BUILD/fuzz-corpus/<target>). Crashes, leaks, sanitizer reports, timeouts and
# out-of-memory inputs are saved as BUILD/fuzz-artifacts/<target>/crash-* (etc.) and make
# the script fail; add each one to tests/fuzz/corpus/<target>/ as crash_<what> once fixed,
# so that the regression tests replay it.
# Usage: tests/fuzz/run_fuzzers.sh BUILD SECONDS [TARGET ...]   (default: every target)
set -uo pipefail
cd "$(dirname "$0")/../.."
build=$1
seconds=$2
shift 2
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then  # every target the build has (EG_FUZZ_TARGETS in CMakeLists.txt)
  for exe in "$build"/fuzz/fuzz_*; do [ -f "$exe" ] && [ -x "$exe" ] && targets+=("${exe##*/fuzz_}"); done
fi
# Memory: a reader may need a few tens of MiB for these small inputs; one allocation
# past 512 MiB or a process past 2.5 GiB (ASan included) is a finding.
flags=(-rss_limit_mb=2560 -malloc_limit_mb=512 -timeout=30 -max_len=300000 -print_final_stats=1)
status=0
for t in "${targets[@]}"; do
  exe="$build/fuzz/fuzz_$t"
  work="$build/fuzz-corpus/$t"
  artifacts="$build/fuzz-artifacts/$t/"
  mkdir -p "$work" "$artifacts"
  dict=()
  [ -f "tests/fuzz/dict/$t.dict" ] && dict=(-dict="tests/fuzz/dict/$t.dict")
  echo "== fuzz_$t: ${seconds}s"
  start=$(date +%s)
  ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$exe" "${flags[@]}" "${dict[@]}" -max_total_time="$seconds" -artifact_prefix="$artifacts" \
    "$work" "tests/fuzz/corpus/$t" > "$build/fuzz-$t.log" 2>&1
  rc=$?
  end=$(date +%s)
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/fuzz-$t.log" | grep -o '[0-9]*$' || true)
  cov=$(grep -o 'cov: [0-9]*' "$build/fuzz-$t.log" | tail -1 || true)
  echo "   $((end - start)) s, ${runs:-?} inputs, $cov, exit $rc (log: $build/fuzz-$t.log)"
  if [ $rc -ne 0 ]; then
    status=1
    grep -m3 -E "ERROR|SUMMARY|Test unit written" "$build/fuzz-$t.log" | sed 's/^/   /'
  fi
done
exit $status
