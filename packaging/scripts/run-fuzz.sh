#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz) with clang, ASan and UBSan; runs
# every input kept in tests/fuzz/regressions/<target>/ (each once crashed);
# then fuzzes all targets at once for SECONDS (default 60) from their seed corpora.
# Fails on any crash, leak, sanitizer report or time-out, naming the input.
#
#   packaging/scripts/run-fuzz.sh [BUILD_DIR] [SECONDS]   (default: build-fuzz 60)
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-build-fuzz}
seconds=${2:-60}
targets=(request message config calibration recording)

# clang and its runtime (libFuzzer, the sanitizers) in the release's default version:
# 14 on Debian 12, 19 on Debian 13.
"$src/packaging/scripts/apt-ensure.sh" fuzz clang libclang-rt-dev

CXX=clang++ cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DOMEGA_BUILD_FUZZERS=ON -DOMEGA_BUILD_TESTS=OFF -DOMEGA_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"

artifacts="$build/fuzz-artifacts"
mkdir -p "$artifacts"
for target in "${targets[@]}"; do
  regressions="$src/tests/fuzz/regressions/$target"
  if compgen -G "$regressions/*" >/dev/null; then
    echo "fuzz_$target: the kept regression inputs"
    "$build/tests/fuzz/fuzz_$target" -runs=1 "$regressions"/*
  fi
done

# All targets at once, each for SECONDS of wall time: on a small machine
# they share the cores, and the whole stage takes SECONDS.
pids=()
for target in "${targets[@]}"; do
  seeds=("$src/tests/fuzz/corpus/$target")
  case $target in
    config) seeds+=("$src/config") ;;  # the shipped files
  esac
  corpus="$build/fuzz-corpus/$target"
  mkdir -p "$corpus"
  "$build/tests/fuzz/fuzz_$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$artifacts/$target-" "$corpus" "${seeds[@]}" \
    >"$build/fuzz-$target.log" 2>&1 &
  pids+=($!)
done
echo "fuzz: ${targets[*]}, $seconds s"
failed=0
for i in "${!targets[@]}"; do
  target=${targets[$i]}
  if wait "${pids[$i]}"; then
    grep -E '^stat::number_of_executed_units' "$build/fuzz-$target.log" | sed "s/^/fuzz_$target: /"
  else
    tail -n 60 "$build/fuzz-$target.log" >&2
    echo "fuzz_$target failed; the input is in $artifacts/ (fix the bug, then keep the input in" \
         "tests/fuzz/regressions/$target/ so it stays fixed)" >&2
    failed=1
  fi
done
[ "$failed" -eq 0 ] || exit 1
echo "fuzz: no crash in ${#targets[@]} targets, $seconds s each"
