#!/usr/bin/env bash
# Builds polydem with AddressSanitizer + UndefinedBehaviorSanitizer (-DPOLYDEM_SANITIZE=ON,
# the default compiler, -O1 -g with assertions and libstdc++ checks on) in build-asan/ and
# runs the fast test tier (docs/testing.md, "Sanitizers"). Any sanitizer report is fatal:
# the process aborts, and every report (also one from a child process whose exit status
# a test does not look at) is written under build-asan/sanitizer-logs/; the script exits
# non-zero when a test fails or any report file exists.
# Environment: BUILD_DIR (default build-asan), CTEST_ARGS (extra ctest arguments, e.g. -R X).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build-asan}"
jobs="$(nproc)"
"$root/scripts/install-deps.sh"
# Debug so that assert() stays on (no NDEBUG), but -O1: the physics tests are ~5x slower
# at -O0. No benchmarks, no MPI (the MPI runtime's own leaks are not ours).
cmake -S "$root" -B "$build" -G Ninja -DPOLYDEM_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g -D_GLIBCXX_ASSERTIONS" \
  -DPOLYDEM_BENCH=OFF -DPOLYDEM_MPI=OFF >/dev/null
cmake --build "$build" -j "$jobs"
logs="$build/sanitizer-logs"
rm -rf "$logs"
mkdir -p "$logs"
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:check_initialization_order=1:strict_init_order=1:detect_stack_use_after_return=1:log_path=$logs/asan"
export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1:log_path=$logs/ubsan"
status=0
# shellcheck disable=SC2086
ctest --test-dir "$build" --output-on-failure -j "$jobs" -L fast ${CTEST_ARGS:-} || status=1
# GCC's UBSan runtime ignores log_path when linked with ASan: its reports only go to the
# test's output, which ctest keeps in LastTest.log (passed tests included).
grep -h -E ': runtime error: |ERROR: (Address|Leak)Sanitizer' "$build"/Testing/Temporary/LastTest*.log \
  >"$logs/ctest-output" 2>/dev/null || rm -f "$logs/ctest-output"
reports=("$logs"/*)
if [ -e "${reports[0]}" ]; then
  status=1
  echo "sanitize: ${#reports[@]} sanitizer report(s):"
  for r in "${reports[@]}"; do
    echo "---- $r"
    cat "$r"
  done
fi
if [ $status -eq 0 ]; then
  echo "sanitize: fast tier passed under ASan+UBSan, no sanitizer report"
else
  echo "sanitize: FAILED"
fi
exit $status
