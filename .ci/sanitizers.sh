#!/usr/bin/env bash
# CI stage: a sanitizer build and the tests it runs, in its own build directory.
#   .ci/sanitizers.sh address   ASan + UBSan (fatal) build of everything, then the whole suite (build-asan/,
#                               shared with .ci/fuzz.sh; the suite includes each fuzz target's corpus replay)
#   .ci/sanitizers.sh thread    TSan build of only what the daemon's concurrency and durability tests
#                               need, then those tests (build-tsan/)
set -euo pipefail
cd "$(dirname "$0")/.."
source .ci/lib.sh

case ${1:-} in
  address)
    cmake -S . -B build-asan "${sanitizer_cmake[@]}" "${asan_cmake_args[@]}" >/dev/null
    cmake --build build-asan -j2
    # The whole suite. Nothing is excluded: the suites that drive npm/jest, pytest, chromium or
    # systemd-analyze run those programs uninstrumented and only our binaries carry the sanitizers.
    ctest --test-dir build-asan --output-on-failure -j2
    ;;
  thread)
    # store_concurrency, server_model_cache (concurrent writers, deletes, per-project locks),
    # store_atomicity, store_crash (kill -9 of a committing child), daemon_durability (a real
    # qpriod under concurrent readers and writers, kill -9, SIGTERM in flight; on SQLite and
    # PostgreSQL), store_postgres (two stores on one database), daemon_replicas (replicas on one
    # PostgreSQL database under concurrent writers), server_large_request_lane (callers handing tasks
    # to the lane's threads), daemon_large_requests (the workers waiting on the lane in a real qpriod) and
    # store_wal_checkpointer (the writer's commit hook signalling the checkpoint thread).
    # Parameterised suites are Backends/<Suite>.
    targets=(store_concurrency_test server_model_cache_test store_atomicity_test store_crash_test
             store_postgres_test daemon_durability_test daemon_replicas_test server_large_request_lane_test
             daemon_large_requests_test store_wal_checkpointer_test qpriod qprio)
    cmake -S . -B build-tsan "${sanitizer_cmake[@]}" -DQPRIO_SANITIZE=thread >/dev/null
    cmake --build build-tsan -j2 --target "${targets[@]}"
    ctest --test-dir build-tsan --output-on-failure -j2 \
      -R '^(Backends/)?(StoreConcurrency|StoreConcurrent|ModelCacheTest|StoreAtomicity|StoreCascade|StoreCrash|PostgresStore|DaemonDurability|DaemonReplicas|LargeRequestLane|DaemonLargeRequests|WalCheckpointer)\.'
    ;;
  *)
    echo "usage: .ci/sanitizers.sh address|thread" >&2
    exit 2
    ;;
esac
