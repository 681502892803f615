#!/usr/bin/env bash
# CI stage: builds the Dockerfile for real and runs the image's qpriod.
#  1. Base images: debian:bookworm and debian:bookworm-slim made locally by mmdebstrap (minbase, from
#     the apt mirror) and `podman import`ed, unless they are already in podman's store.
#  2. podman build --isolation=chroot --network host --pull=never (no registry is contacted).
#  3. Containers cannot be started here (the OCI runtime may not set rlimits), so the image is checked
#     through its root: a created (never started) container is mounted and its binaries run with
#     chroot as the image's user (uid 10001): ldd finds every library, qprio --version, qpriod on a
#     loopback port answers /healthz, refuses an unauthenticated request, runs an authenticated taxi
#     benchmark, accepts a cycle and ranks its tests, passes the image's health-check script, and
#     stops cleanly on SIGTERM.
# Skipped, with the reason, where podman or mmdebstrap is missing or podman cannot build at all (a
# probe build of a one-file image fails); a Dockerfile that does not build or an image that lacks a
# runtime library fails the stage.
set -euo pipefail
cd "$(dirname "$0")/.."
image=localhost/qprio:ci
skip() { echo "image: SKIPPED: $*" >&2; exit 0; }
fail() { echo "image: FAILED: $*" >&2; exit 1; }

command -v podman >/dev/null 2>&1 || skip "podman is not installed (deploy/install-deps.sh --ci-stages installs it)"
command -v mmdebstrap >/dev/null 2>&1 || skip "mmdebstrap is not installed (deploy/install-deps.sh --ci-stages installs it)"
[[ $(id -u) -eq 0 ]] || skip "needs root for podman's chroot isolation and for chroot"

work=$(mktemp -d)
ctr=
daemon_pid=
cleanup() {
  if [[ -n $daemon_pid ]] && kill -0 "$daemon_pid" 2>/dev/null; then kill -KILL "$daemon_pid" 2>/dev/null || true; fi
  if [[ -n $ctr ]]; then
    podman umount "$ctr" >/dev/null 2>&1 || true
    podman rm -f -v "$ctr" >/dev/null 2>&1 || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

# Can podman build here at all?
printf 'probe\n' >"$work/probe.txt"
printf 'FROM scratch\nCOPY probe.txt /probe.txt\n' >"$work/Containerfile"
if ! probe_log=$(podman build --isolation=chroot --pull=never -q -t localhost/qprio-ci-probe:latest -f "$work/Containerfile" "$work" 2>&1); then
  skip "podman cannot build on this machine: $(tail -n 1 <<<"$probe_log")"
fi
podman rmi -f localhost/qprio-ci-probe:latest >/dev/null 2>&1 || true

# 1. Base images.
for tag in bookworm bookworm-slim; do
  if ! podman image exists "localhost/debian:$tag"; then
    if [[ ! -s $work/bookworm.tar ]]; then
      echo "image: mmdebstrap bookworm (minbase)"
      mmdebstrap --variant=minbase --quiet bookworm "$work/bookworm.tar" || fail "mmdebstrap could not make the bookworm root"
    fi
    podman import -q "$work/bookworm.tar" "localhost/debian:$tag" >/dev/null
  fi
done
rm -f "$work/bookworm.tar"

# 2. The real build (the build context is filtered by .dockerignore: no local build directories).
echo "image: podman build"
podman build --isolation=chroot --network host --pull=never --layers -t "$image" -f Dockerfile . \
  >"$work/build.log" 2>&1 || { tail -n 40 "$work/build.log" >&2; fail "the Dockerfile does not build"; }
[[ $(podman image inspect --format '{{.Config.User}}' "$image") == qprio ]] || fail "the image's USER is not qprio"

# 3. The image's root, writable through a created container's layer.
ctr=$(podman create "$image")
root=$(podman mount "$ctr")
chroot_bin=$(command -v chroot)
as_user=(env -i PATH=/usr/local/bin:/usr/bin:/bin "$chroot_bin" --userspec=10001:10001 "$root")
missing=$(chroot "$root" ldd /usr/local/bin/qpriod /usr/local/bin/qprio | grep 'not found' || true)
[[ -z $missing ]] || fail "the image lacks runtime libraries: $missing"
"${as_user[@]}" /usr/local/bin/qprio --version >/dev/null || fail "qprio --version fails in the image"

token=$(od -An -N16 -tx1 /dev/urandom | tr -d ' \n')
env -i PATH=/usr/bin:/bin QPRIO_TOKEN="$token" QPRIO_LISTEN=127.0.0.1:0 QPRIO_DB=/var/lib/qprio/qprio.db \
  "$chroot_bin" --userspec=10001:10001 "$root" /usr/local/bin/qpriod --port-file /var/lib/qprio/port \
  >"$work/qpriod.log" 2>&1 &
daemon_pid=$!
for _ in $(seq 300); do
  [[ -s $root/var/lib/qprio/port ]] && break
  kill -0 "$daemon_pid" 2>/dev/null || { cat "$work/qpriod.log" >&2; fail "qpriod exited at start in the image"; }
  sleep 0.1
done
port=$(cat "$root/var/lib/qprio/port" 2>/dev/null) || fail "qpriod wrote no port file within 30 s"
base=http://127.0.0.1:$port
auth=(-H "Authorization: Bearer $token")
status() { curl -s -o "$work/body" -w '%{http_code}' "$@"; }

[[ $(status "$base/healthz") == 200 ]] || fail "/healthz does not answer 200"
[[ $(status -X POST -d '{}' "$base/api/v1/benchmarks/taxi") == 401 ]] || fail "an unauthenticated request is not refused"
[[ $(status "${auth[@]}" -X POST -H 'Content-Type: application/json' \
      -d '{"episodes":300,"eval_episodes":10,"max_steps":50,"seed":7}' "$base/api/v1/benchmarks/taxi") == 200 ]] \
  || fail "the authenticated taxi benchmark fails: $(cat "$work/body")"
grep -q '"hyperparameters"' "$work/body" || fail "the taxi answer has no hyperparameters"
cycle='{"cycle":"1","results":[{"test":"a","verdict":"failed","duration":2},{"test":"b","verdict":"passed","duration":1}]}'
[[ $(status "${auth[@]}" -X POST -H 'Content-Type: application/json' -d "$cycle" "$base/api/v1/projects/image-check/cycles") == 201 ]] \
  || fail "posting a cycle fails: $(cat "$work/body")"
[[ $(status "${auth[@]}" -X POST -H 'Content-Type: application/json' -d '{"tests":["b","a","c"]}' \
      "$base/api/v1/projects/image-check/prioritize") == 200 ]] || fail "prioritize fails: $(cat "$work/body")"
[[ $(status "${auth[@]}" "$base/api/v1/projects/image-check/cycles/1") == 200 ]] || fail "the posted cycle cannot be read back"
env -i PATH=/usr/bin:/bin QPRIO_LISTEN="127.0.0.1:$port" "$chroot_bin" --userspec=10001:10001 "$root" /usr/local/bin/qprio-healthcheck \
  || fail "the image's health-check script fails"
[[ $(stat -c %u "$root/var/lib/qprio/qprio.db") == 10001 ]] || fail "the database is not owned by the image's user"

kill -TERM "$daemon_pid"
rc=0
wait "$daemon_pid" || rc=$?
daemon_pid=
((rc == 0)) || { cat "$work/qpriod.log" >&2; fail "qpriod exited $rc on SIGTERM"; }
echo "image: ok ($image builds; qpriod in its root as uid 10001 served healthz, auth, taxi, a cycle, prioritize and the health check)"
