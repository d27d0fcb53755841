#!/usr/bin/env bash
# Builds the libFuzzer targets (preset `fuzz`: clang-14, coverage + ASan + UBSan) and runs each one
# for a while on a scratch copy of its seed corpus. docs/fuzzing.md.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() {
  cat <<'USAGE'
Usage: scripts/fuzz.sh [--seconds N] [--build-dir DIR] [--jobs J] [--no-build] [TARGET...]

Configures and builds the `fuzz` preset, then runs every fuzz target (or only the TARGETs named:
hsc hsc_session rdt ati_can robot_config object_config target_config) for N seconds each
(libFuzzer -max_total_time, default 60), one after the other.

Each target starts from tests/fuzz/corpus/<target>/ and tests/fuzz/regressions/<target>/, copied
to DIR/corpus-work/<target>/ (the fuzzer adds what it finds there, never to the committed corpus).
Crash inputs go to DIR/artifacts/<target>/, the fuzzer's output to DIR/logs/<target>.log.
Prints per target: executions, executions per second, coverage (edges) and features, corpus size,
crashes. Exit status: 0 when no target crashed, 1 when any did, 2 on a usage or build error.

  --seconds N      run time per target [s] (default 60)
  --build-dir DIR  build directory (default build/fuzz, the preset's)
  --jobs J         build parallelism (default 2)
  --no-build       skip configure and build (use what DIR holds)
  --help           this text

A crash becomes a regression test: copy DIR/artifacts/<target>/crash-* to
tests/fuzz/regressions/<target>/, fix the bug; dualarm_fuzz_replay_tests then replays it in every
normal test run.
USAGE
}

all_targets=(hsc hsc_session rdt ati_can robot_config object_config target_config)
seconds=60
build_dir=build/fuzz
jobs=2
do_build=1
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) [ $# -ge 2 ] || { echo "fuzz.sh: --seconds needs a value" >&2; exit 2; }; seconds="$2"; shift 2 ;;
    --build-dir) [ $# -ge 2 ] || { echo "fuzz.sh: --build-dir needs a value" >&2; exit 2; }; build_dir="$2"; shift 2 ;;
    --jobs) [ $# -ge 2 ] || { echo "fuzz.sh: --jobs needs a value" >&2; exit 2; }; jobs="$2"; shift 2 ;;
    --no-build) do_build=0; shift ;;
    --help|-h) usage; exit 0 ;;
    -*) echo "fuzz.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *)
      if [[ " ${all_targets[*]} " != *" $1 "* ]]; then
        echo "fuzz.sh: unknown target '$1' (targets: ${all_targets[*]})" >&2
        exit 2
      fi
      targets+=("$1"); shift ;;
  esac
done
[[ "$seconds" =~ ^[1-9][0-9]*$ ]] || { echo "fuzz.sh: --seconds must be a positive integer" >&2; exit 2; }
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "fuzz.sh: --jobs must be a positive integer" >&2; exit 2; }
[ ${#targets[@]} -gt 0 ] || targets=("${all_targets[@]}")

if ! command -v clang++-14 >/dev/null 2>&1; then
  echo "fuzz.sh: clang++-14 not found: run scripts/setup.sh --fuzz (installs clang and libclang-rt-14-dev)" >&2
  exit 2
fi
if [ "$do_build" -eq 1 ]; then
  mkdir -p "$build_dir"
  cmake --preset fuzz -B "$build_dir" >"$build_dir/configure.log" 2>&1 || {
    cat "$build_dir/configure.log" >&2; echo "fuzz.sh: configure failed" >&2; exit 2; }
  cmake --build "$build_dir" --target dualarm_fuzzers -j "$jobs" || { echo "fuzz.sh: build failed" >&2; exit 2; }
fi

mkdir -p "$build_dir/logs" "$build_dir/artifacts" "$build_dir/corpus-work"
# ASan: report leaks too; abort so that the artifact is written. UBSan: every report is fatal.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"

status=0
summary=()
for t in "${targets[@]}"; do
  exe="$build_dir/bin/fuzz_$t"
  [ -x "$exe" ] || { echo "fuzz.sh: $exe not built" >&2; exit 2; }
  work="$build_dir/corpus-work/$t"
  art="$build_dir/artifacts/$t"
  log="$build_dir/logs/$t.log"
  mkdir -p "$work" "$art"
  cp -n tests/fuzz/corpus/"$t"/* "$work"/ 2>/dev/null || true
  for f in tests/fuzz/regressions/"$t"/*; do [ -f "$f" ] && cp -n "$f" "$work"/; done
  before=$(find "$art" -type f | wc -l)
  echo "=== fuzz_$t: ${seconds} s ==="
  rc=0
  "$exe" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$art/" "$work" >"$log" 2>&1 || rc=$?
  after=$(find "$art" -type f | wc -l)
  crashes=$((after - before))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -oE 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+' "$log" | tail -1 || true)
  result="ok"
  if [ "$rc" -ne 0 ] || [ "$crashes" -gt 0 ]; then
    result="CRASH (exit $rc): $(grep -m1 -E 'ERROR: |fuzz property violated|runtime error|deadly signal' "$log" || echo 'see log')"
    status=1
    [ "$crashes" -gt 0 ] || crashes=1
  fi
  line=$(printf '%-14s execs %-10s exec/s %-7s %-32s crashes %s  %s' "$t" "${execs:-?}" "${rate:-?}" "${cov:-cov: ?}" "$crashes" "$result")
  echo "$line"
  summary+=("$line")
done

echo
echo "=== fuzz summary: ${seconds} s per target, $(date -u +%Y-%m-%dT%H:%MZ), logs in $build_dir/logs ==="
printf '%s\n' "${summary[@]}"
if [ "$status" -ne 0 ]; then
  echo "crash inputs: $build_dir/artifacts/<target>/ (copy to tests/fuzz/regressions/<target>/, docs/fuzzing.md)"
fi
exit "$status"
