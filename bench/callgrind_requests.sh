#!/usr/bin/env bash
# Instruction counts of one 100,000-test request, repeatable on a shared machine: qpriod under
# valgrind --tool=callgrind with instrumentation off, the size curve's bodies (scale_bench --write-bodies) posted
# with curl, instrumentation on only around the third cycle's POST and around one prioritize of the same names.
#   bench/callgrind_requests.sh BUILD_DIR OUT_DIR [TESTS]
# Writes OUT_DIR/post.out and OUT_DIR/prioritize.out (callgrind_annotate reads them) and prints the totals.
set -euo pipefail
build=${1:?build dir}
out=${2:?output dir}
tests=${3:-100000}
mkdir -p "$out"
out=$(cd "$out" && pwd)
work=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$work"' EXIT

"$build/bin/scale_bench" --write-bodies "$work/bodies" "$tests"
valgrind --tool=callgrind --instr-atstart=no --callgrind-out-file="$work/cg.%p" \
  "$build/bin/qpriod" --listen 127.0.0.1:0 --db "$work/cg.db" --port-file "$work/port" --log-level warn \
  2>"$work/valgrind.log" &
pid=$!
for _ in $(seq 600); do [[ -s "$work/port" ]] && break; sleep 0.5; done
port=$(cat "$work/port")
post() { curl -sS -o /dev/null -w '%{http_code} %{time_total}s\n' -H 'Content-Type: application/json' \
  --data-binary "@$work/bodies/$2" "http://127.0.0.1:$port/api/v1/projects/scale/$1"; }
measure() {  # name route body
  callgrind_control -z "$pid" >/dev/null
  callgrind_control -i on "$pid" >/dev/null
  post "$2" "$3"
  callgrind_control -i off "$pid" >/dev/null
  callgrind_control -d "$1" "$pid" >/dev/null
  sleep 1
  local dump
  dump=$(ls -t "$work"/cg.$pid.* | head -1)
  cp "$dump" "$out/$1.out"
  echo "$1: $(callgrind_annotate "$out/$1.out" 2>/dev/null | awk '/PROGRAM TOTALS/ {print $1}') instructions"
}
post cycles cycle-0.json
post cycles cycle-1.json
measure post cycles cycle-2.json
measure prioritize prioritize prioritize.json
