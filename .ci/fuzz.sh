#!/usr/bin/env bash
# CI stage: builds the libFuzzer targets of tests/fuzz (clang, ASan + UBSan, in build-asan/ beside the
# sanitizer suite: the same instrumented libraries, so only the targets compile here) and runs
# each for QPRIO_FUZZ_SECONDS (default 30) from its seed corpus: tests/fuzz/<name>_fuzz.cpp builds
# <name>_fuzz, seeded from tests/fuzz/corpus/<name>/.
# Any crash, leak, sanitizer report, contract check (FUZZ_CHECK) or input slower than 10 s fails the
# stage; the input is kept as build-asan/fuzz/artifacts/<target>-crash-* (or leak-, timeout-, oom-).
# New inputs the fuzzer finds go to a scratch directory, never into the repository.
# Usage: .ci/fuzz.sh [TARGET...]   (default: every tests/fuzz/*_fuzz.cpp; e.g. .ci/fuzz.sh cycle_request_fuzz)
set -euo pipefail
cd "$(dirname "$0")/.."
source .ci/lib.sh
seconds=${QPRIO_FUZZ_SECONDS:-30}

cmake -S . -B build-asan "${sanitizer_cmake[@]}" "${asan_cmake_args[@]}" >/dev/null
targets=("$@")
if ((${#targets[@]} == 0)); then
  for src in tests/fuzz/*_fuzz.cpp; do targets+=("$(basename "$src" .cpp)"); done
fi
cmake --build build-asan -j2 --target "${targets[@]}"

out=build-asan/fuzz
artifacts=$out/artifacts
scratch=$out/scratch
mkdir -p "$artifacts"
failed=()
for target in "${targets[@]}"; do
  corpus=tests/fuzz/corpus/${target%_fuzz}
  [[ -d $corpus ]] || { echo "fuzz: $target has no seed corpus $corpus" >&2; failed+=("$target"); continue; }
  rm -rf "${scratch:?}/$target" && mkdir -p "$scratch/$target"
  echo "fuzz: $target for ${seconds}s"
  if ! "build-asan/bin/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$artifacts/$target-" "$scratch/$target" "$corpus" >"$out/$target.log" 2>&1; then
    tail -n 60 "$out/$target.log" >&2
    echo "fuzz: $target FAILED (log $out/$target.log, input in $artifacts/)" >&2
    failed+=("$target")
  else
    grep -E '^stat::number_of_executed_units|^Done ' "$out/$target.log" | tr '\n' ' ' | sed "s/^/fuzz: $target ok: /"
    echo
  fi
done
if ((${#failed[@]})); then
  echo "fuzz: failed: ${failed[*]}" >&2
  exit 1
fi
