#!/usr/bin/env bash
# qpriod under load, on a temporary database: prioritize throughput for a 100-test project over 16
# concurrent connections (wrk), and resident memory with 100 projects of 1,000 tests each.
# Usage: bench/daemon_load.sh [BUILD_DIR] [SECONDS]   (needs wrk and curl; reports, asserts nothing)
set -euo pipefail
build_dir=${1:-build}
seconds=${2:-10}
qpriod="$build_dir/bin/qpriod"
[ -x "$qpriod" ] || { echo "no $qpriod: build the qpriod target first" >&2; exit 2; }
command -v wrk >/dev/null || { echo "wrk is not installed (apt-get install wrk)" >&2; exit 2; }

work=$(mktemp -d -t qpriod-load-XXXXXX)
pid=""
cleanup() {
  if [ -n "$pid" ]; then kill -TERM "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

# Access lines at info level put the log writer in the measurement; QPRIO_BENCH_LOG_LEVEL=info measures
# with them (the default configuration).
"$qpriod" --listen 127.0.0.1:0 --db "$work/load.db" --port-file "$work/port" --threads 16 --log-level ${QPRIO_BENCH_LOG_LEVEL:-warn} \
  >"$work/qpriod.log" 2>&1 &
pid=$!
for _ in $(seq 1 200); do [ -s "$work/port" ] && break; sleep 0.05; done
port=$(cat "$work/port")
base="http://127.0.0.1:$port"

# cycle_body ID N SALT: N tests, a few failing, as the cycles endpoint expects.
cycle_body() {
  awk -v id="$1" -v n="$2" -v salt="$3" 'BEGIN {
    printf "{\"cycle\":\"%s\",\"results\":[", id
    for (k = 0; k < n; k++) {
      verdict = ((k * 7 + salt) % 53 == 0) ? "failed" : "passed"
      printf "%s{\"test\":\"suite.Test%d\",\"verdict\":\"%s\",\"duration\":%.2f}", (k ? "," : ""), k, verdict, 0.05 + (k % 97) / 10
    }
    printf "]}"
  }'
}
post_cycle() {  # PROJECT ID N SALT
  cycle_body "$2" "$3" "$4" >"$work/body.json"
  code=$(curl -s -o /dev/null -w '%{http_code}' -H 'Content-Type: application/json' \
    --data-binary @"$work/body.json" "$base/api/v1/projects/$1/cycles")
  [ "$code" = 201 ] || [ "$code" = 200 ] || { echo "POST cycle failed: $code" >&2; exit 1; }
}

echo "== prioritize throughput: 100-test project, 16 connections, ${seconds}s"
for c in 1 2 3 4 5; do post_cycle load "c$c" 100 "$c"; done
tests=$(awk 'BEGIN { for (k = 0; k < 100; k++) printf "%s\"suite.Test%d\"", (k ? "," : ""), k }')
cat >"$work/prioritize.lua" <<LUA
wrk.method = "POST"
wrk.body = '{"tests":[$tests]}'
wrk.headers["Content-Type"] = "application/json"
local errors = 0
response = function(status, headers, body) if status ~= 200 then errors = errors + 1 end end
done = function(summary, latency, requests)
  io.write(string.format("non-200 responses: %d, socket errors: connect %d read %d write %d timeout %d\n",
    summary.errors.status, summary.errors.connect, summary.errors.read, summary.errors.write, summary.errors.timeout))
  io.write(string.format("latency p50 %.2f ms, p99 %.2f ms\n", latency:percentile(50) / 1000, latency:percentile(99) / 1000))
end
LUA
wrk -t2 -c16 -d"${seconds}s" -s "$work/prioritize.lua" "$base/api/v1/projects/load/prioritize"
echo "== GET prioritize (recent tests from the store), same load"
wrk -t2 -c16 -d"${seconds}s" -s /dev/null "$base/api/v1/projects/load/prioritize" | grep -E "Requests/sec|Non-2xx|errors|Latency"

echo "== resident memory: 100 projects x 1,000 tests"
rss_before=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status")
for p in $(seq 1 100); do
  post_cycle "proj$p" c1 1000 "$p"
  post_cycle "proj$p" c2 1000 "$((p + 1))"
done
rss_after=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status")
db_bytes=$(curl -s "$base/metrics" | awk '/^qpriod_database_size_bytes/ {print $2}')
cached=$(curl -s "$base/metrics" | awk '/^qpriod_projects_cached/ {print $2}')
echo "VmRSS before: $((rss_before / 1024)) MiB, after 100 projects (2 cycles each): $((rss_after / 1024)) MiB; projects cached: $cached; database: $((db_bytes / 1024 / 1024)) MiB"
