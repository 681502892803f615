#!/usr/bin/env bash
# Container health check: GET /healthz on qpriod's port using bash alone (the runtime image has no
# curl). Exit 0 when it answers 200. Port: $1, else the port of QPRIO_LISTEN, else 8080.
set -euo pipefail
listen=${QPRIO_LISTEN:-127.0.0.1:8080}
port=${1:-${listen##*:}}
exec 3<>"/dev/tcp/127.0.0.1/${port}"
printf 'GET /healthz HTTP/1.0\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n' >&3
IFS= read -r -t 5 status_line <&3
[[ $status_line == "HTTP/1."[01]" 200"* ]]
