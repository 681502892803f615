#!/usr/bin/env bash
# A local PostgreSQL 15 for the benchmarks, with the durability qpriod ships with: fsync on and
# synchronous_commit=on (a commit returns once its WAL is flushed). Unix socket only, in DIR.
#   bench/postgres_cluster.sh start DIR   # prints the --db URI
#   build/bin/daemon_bench --db "$(bench/postgres_cluster.sh uri DIR)"
#   bench/postgres_cluster.sh stop DIR    # stops the server and removes DIR
# Runs the server as the `postgres` system user when called as root (PostgreSQL refuses root).
set -euo pipefail
bin=/usr/lib/postgresql/15/bin
action=${1:?usage: postgres_cluster.sh start|uri|stop DIR}
dir=${2:?usage: postgres_cluster.sh start|uri|stop DIR}
as_owner() { if [[ $(id -u) -eq 0 ]]; then runuser -u postgres -- "$@"; else "$@"; fi; }
uri() { echo "postgresql://postgres@/qprio?host=$dir&port=5432"; }
case $action in
  start)
    mkdir -p "$dir"
    [[ $(id -u) -eq 0 ]] && chown postgres: "$dir"
    cd "$dir"
    as_owner "$bin/initdb" -D "$dir/data" -U postgres -A trust -E UTF8 --locale=C >/dev/null
    as_owner "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w \
      -o "-c listen_addresses='' -c unix_socket_directories='$dir' -c port=5432 -c synchronous_commit=on -c fsync=on" start >/dev/null
    as_owner "$bin/psql" -h "$dir" -U postgres -d postgres -qc 'CREATE DATABASE qprio' >/dev/null
    uri
    ;;
  uri) uri ;;
  stop)
    cd "$dir"
    as_owner "$bin/pg_ctl" -D "$dir/data" -m fast -w stop >/dev/null
    rm -rf "$dir"
    ;;
  *) echo "usage: postgres_cluster.sh start|uri|stop DIR" >&2; exit 2 ;;
esac
