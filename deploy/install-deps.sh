#!/usr/bin/env bash
# Installs the Debian 12 packages qprio needs to build, test and benchmark.
# --ci-stages also installs what .ci/run's later stages need (sanitizer and fuzz builds with clang,
# the image build with podman and mmdebstrap); the plain build, the Dockerfile's build stage and the
# README's test command do not carry them.
# Idempotent: when every package is present it only asks dpkg (once) and exits quietly.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libcpp-httplib-dev nlohmann-json3-dev libsimdjson-dev libsqlite3-dev sqlite3
  # The PostgreSQL backend builds against libpq; its tests start a throwaway PostgreSQL 15 server.
  libpq-dev postgresql
  libspdlog-dev libfmt-dev libcli11-dev libpugixml-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libssl-dev zlib1g-dev libbrotli-dev
  curl
  python3-pytest python3-pytest-rerunfailures
  # The dashboard: Chart.js is embedded into qpriod at build time; Chromium runs its browser tests.
  libjs-chart.js chromium
)
if [[ ${1:-} == --ci-stages ]]; then
  packages+=(clang libclang-rt-14-dev podman mmdebstrap)
elif [[ -n ${1:-} ]]; then
  echo "usage: install-deps.sh [--ci-stages]" >&2
  exit 2
fi
# Load generator for the daemon benchmark; optional so a minimal build never fails on it.
optional=(wrk)

# One dpkg-query for every package (it is slow per call on a busy machine); a package it does not
# know prints nothing and so counts as missing.
declare -A installed=()
while IFS=$'\t' read -r name status; do
  if [[ $status == 'install ok installed' ]]; then installed[$name]=1; fi
done < <(dpkg-query -W -f='${Package}\t${Status}\n' "${packages[@]}" "${optional[@]}" 2>/dev/null || true)
missing=()
for p in "${packages[@]}" "${optional[@]}"; do
  [[ -n ${installed[$p]:-} ]] || missing+=("$p")
done
# Jest for the client tests (tests/integration/client_jest_test.cpp installs jest from npm itself). Checked by
# command, not package: a Node.js from another source (e.g. NodeSource, which bundles npm) counts.
if ! command -v node >/dev/null 2>&1; then missing+=(nodejs); fi
if ! command -v npm >/dev/null 2>&1; then missing+=(npm); fi
((${#missing[@]} == 0)) && exit 0

sudo=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install-deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi

echo "install-deps: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq >/dev/null
required_missing=()
optional_missing=()
for p in "${missing[@]}"; do
  if [[ " ${optional[*]} " == *" $p "* ]]; then optional_missing+=("$p"); else required_missing+=("$p"); fi
done
if ((${#required_missing[@]})); then
  "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${required_missing[@]}" >/dev/null
fi
if ((${#optional_missing[@]})); then
  "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${optional_missing[@]}" >/dev/null \
    || echo "install-deps: optional packages not installed: ${optional_missing[*]}" >&2
fi
