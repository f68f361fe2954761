#!/usr/bin/env bash
# Builds the libFuzzer harnesses (fuzz/, docs/testing.md "Fuzzing") with clang-14, replays
# every file of the seed corpus fuzz/corpus/<name>/, then fuzzes each harness for SECONDS
# (default 60) from a copy of that corpus (the repository corpus is never written).
# Deterministic: a fixed libFuzzer -seed and one process, so the same build, corpus and
# seed give the same input sequence; a run differs from another only in how far it gets
# in SECONDS (FUZZ_RUNS bounds by executions instead, reproducible exactly).
# Exits non-zero when a seed fails or any harness finds a crash, a sanitizer report, an
# unexpected exception, a timeout or an out-of-memory, and prints the reproducer paths.
# Environment: BUILD_DIR (default build-fuzz), FUZZERS (default "scene experiment checkpoint"),
#   FUZZ_SEED (default 1), FUZZ_RUNS (default: unbounded, -runs), FUZZ_TIMEOUT (s per
#   input, default 10), FUZZ_RSS_MB (default 2048), FUZZ_OUT (default BUILD_DIR/fuzz-out).
set -euo pipefail
secs="${1:-60}"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build-fuzz}"
fuzzers="${FUZZERS:-scene experiment checkpoint}"
seed="${FUZZ_SEED:-1}"
runs="${FUZZ_RUNS:--1}"
timeout="${FUZZ_TIMEOUT:-10}"
rss="${FUZZ_RSS_MB:-2048}"
out="${FUZZ_OUT:-$build/fuzz-out}"
"$root/scripts/install-deps.sh"
# Debug with -O1: assert() and the libstdc++ checks stay on. No OpenMP: one fuzzing process
# runs one thread anyway, and clang's OpenMP runtime (libomp-14-dev) is not a dependency.
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -G Ninja -DPOLYDEM_FUZZ=ON \
  -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g -D_GLIBCXX_ASSERTIONS" \
  -DPOLYDEM_OPENMP=OFF -DPOLYDEM_TESTS=OFF -DPOLYDEM_BENCH=OFF -DPOLYDEM_MPI=OFF >/dev/null
# shellcheck disable=SC2046
cmake --build "$build" -j "$(nproc)" --target $(for f in $fuzzers; do printf 'fuzz_%s ' "$f"; done)
rm -rf "$out"
mkdir -p "$out"
echo "fuzz: output in $out (logs, crash reproducers); seed $seed, ${secs}s per harness"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:halt_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:abort_on_error=1:print_stacktrace=1}"
common=(-timeout="$timeout" -rss_limit_mb="$rss" -malloc_limit_mb="$rss")
status=0
for f in $fuzzers; do
  bin="$build/fuzz/fuzz_$f"
  seeds=("$root/fuzz/corpus/$f"/*)
  mkdir -p "$out/$f/corpus" "$out/$f/artifacts"
  # 1. Replay: every seed file once, each must pass.
  if "$bin" "${common[@]}" -artifact_prefix="$out/$f/artifacts/" "${seeds[@]}" >"$out/$f/replay.log" 2>&1; then
    echo "fuzz: $f: ${#seeds[@]} seed files replayed, ok"
  else
    status=1
    echo "fuzz: $f: seed replay FAILED; log $out/$f/replay.log"
    tail -40 "$out/$f/replay.log"
    continue
  fi
  # 2. Fuzz from a copy of the seed corpus (the text harnesses with the TOML dictionary).
  cp "${seeds[@]}" "$out/$f/corpus/"
  dict=()
  [ "$f" = checkpoint ] || dict=(-dict="$root/fuzz/toml.dict")
  start=$SECONDS
  if "$bin" "${common[@]}" "${dict[@]}" -seed="$seed" -runs="$runs" -max_total_time="$secs" -print_final_stats=1 \
      -artifact_prefix="$out/$f/artifacts/" "$out/$f/corpus" >"$out/$f/log" 2>&1; then
    echo "fuzz: $f: ok, $(grep -m1 stat::number_of_executed_units "$out/$f/log" | awk '{print $2}') executions" \
      "in $((SECONDS - start)) s, corpus $(find "$out/$f/corpus" -type f | wc -l) files"
  else
    status=1
    echo "fuzz: $f: FAILED after $((SECONDS - start)) s; log $out/$f/log"
    tail -60 "$out/$f/log"
    for a in "$out/$f/artifacts/"*; do
      [ -e "$a" ] || continue
      echo "fuzz: reproducer $a  (replay: $bin $a)"
    done
  fi
done
[ $status -eq 0 ] && echo "fuzz: all harnesses ok" || echo "fuzz: FAILED"
exit $status
