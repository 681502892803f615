#!/usr/bin/env bash
# Offline checks of the Dockerfile, for machines without a Docker engine (the test suite runs this):
#  - every file the Dockerfile COPYs from the context exists;
#  - the build stage runs deploy/install-deps.sh and the same CMake commands as .ci/run;
#  - deploy/runtime-packages.txt names exactly the Debian packages of the shared libraries that the
#    built qpriod and qprio link (ldd + dpkg -S), apart from what debian:bookworm-slim already has;
#  - the runtime stage: bookworm-slim, a non-root USER, VOLUME /var/lib/qprio, EXPOSE 8080, a
#    HEALTHCHECK, and listening on 0.0.0.0.
# Usage: deploy/check-image.sh BIN_DIR   (the directory holding the built qpriod and qprio)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin_dir=${1:?usage: check-image.sh BIN_DIR}
dockerfile=$root/Dockerfile
failures=0
fail() { echo "check-image: $*" >&2; failures=$((failures + 1)); }

# 1. COPY sources (not --from=stage ones) exist in the build context.
copied=0
while IFS= read -r line; do
  read -ra words <<<"$line"
  [[ " ${words[*]} " == *" --from="* ]] && continue
  args=()
  for w in "${words[@]:1}"; do [[ $w == --* ]] || args+=("$w"); done
  for src in "${args[@]:0:${#args[@]}-1}"; do
    if [[ -e $root/$src ]]; then copied=$((copied + 1)); else fail "Dockerfile copies $src, which does not exist"; fi
  done
done < <(grep -E '^COPY[[:space:]]' "$dockerfile")

# 2. The build stage builds the way CI does.
grep -q '^RUN ./deploy/install-deps.sh$' "$dockerfile" || fail "the build stage does not run ./deploy/install-deps.sh"
build_cmd=$(sed -n 's/^RUN \(cmake -S .*\)$/\1/p' "$dockerfile")
[[ -n $build_cmd ]] || fail "the build stage has no 'RUN cmake -S ...' line"
# The image may build only the binaries it ships: CI's command plus `--target qpriod qprio`.
ci_cmd=${build_cmd% --target qpriod qprio}
[[ -n $build_cmd ]] && ! grep -qF -- "$ci_cmd" "$root/.ci/run" && fail "'$ci_cmd' is not what .ci/run runs"

# 3. Runtime packages against ldd. One dpkg call for all paths and one for all dependencies:
# dpkg is slow per call on a busy machine.
declare -A needed=() listed=() closure=() depends=() owner=()
base_packages=(libc6 libgcc-s1 libstdc++6)
libs=()
for binary in qpriod qprio; do
  [[ -x $bin_dir/$binary ]] || { fail "$bin_dir/$binary is missing (build it first)"; continue; }
  # Sanitizer runtimes (a GCC -DQPRIO_SANITIZE build links libasan, libubsan or libtsan) belong to
  # that CI build only: the image's build stage never sanitizes, which check 2 holds it to.
  while IFS= read -r lib; do libs+=("$lib"); done < <(ldd "$bin_dir/$binary" |
    awk '$2 == "=>" && $3 ~ /^\// && $1 !~ /^lib(asan|ubsan|tsan|lsan|hwasan)\.so/ {print $3}')
done
# Merged /usr: dpkg may know a library under /lib or /usr/lib; ask for every spelling at once.
candidates=()
for lib in "${libs[@]}"; do candidates+=("$lib" "${lib#/usr}" "/usr$lib" "$(readlink -f "$lib")"); done
while IFS= read -r line; do
  pkgs=${line%%: /*}
  path=/${line#*: /}
  owner[$path]=${pkgs%%,*}
done < <(dpkg -S "${candidates[@]}" 2>/dev/null | grep -v '^diversion')
for lib in "${libs[@]}"; do
  pkg=
  for candidate in "$lib" "${lib#/usr}" "/usr$lib" "$(readlink -f "$lib")"; do
    [[ -n ${owner[$candidate]:-} ]] && { pkg=${owner[$candidate]%%:*}; break; }
  done
  if [[ -n $pkg ]]; then needed[$pkg]=1; else fail "no Debian package owns $lib"; fi
done
while IFS= read -r pkg; do
  [[ -z $pkg || $pkg == \#* ]] && continue
  listed[$pkg]=1
done <"$root/deploy/runtime-packages.txt"
while IFS=$'\t' read -r pkg deps; do depends[$pkg]=$deps; done \
  < <(dpkg-query -W -f='${Package}\t${Depends}, ${Pre-Depends}\n' 2>/dev/null)
# What installing the listed packages brings along (their Depends, transitively).
queue=("${!listed[@]}")
while ((${#queue[@]})); do
  pkg=${queue[0]}
  queue=("${queue[@]:1}")
  [[ -n ${closure[$pkg]:-} ]] && continue
  closure[$pkg]=1
  [[ -n ${depends[$pkg]+set} ]] || { fail "$pkg is not installed here, cannot check it"; continue; }
  for dep in $(tr ',|' '\n\n' <<<"${depends[$pkg]}" | sed 's/(.*)//; s/:any//; s/[[:space:]]//g' | grep -v '^$'); do
    queue+=("$dep")
  done
done
for pkg in "${!needed[@]}"; do
  [[ " ${base_packages[*]} " == *" $pkg "* ]] && continue
  [[ -n ${closure[$pkg]:-} ]] || fail "the binaries link a library from $pkg, which deploy/runtime-packages.txt does not bring in"
done
for pkg in "${!listed[@]}"; do
  [[ -n ${needed[$pkg]:-} ]] || fail "deploy/runtime-packages.txt lists $pkg, but neither binary links it"
done

# 4. Runtime stage facts the issue fixes.
grep -q '^FROM debian:bookworm AS build$' "$dockerfile" || fail "the build stage is not FROM debian:bookworm AS build"
grep -q '^FROM debian:bookworm-slim$' "$dockerfile" || fail "the runtime stage is not FROM debian:bookworm-slim"
user=$(sed -n 's/^USER[[:space:]]\+//p' "$dockerfile" | tail -1)
[[ -n $user && $user != root && $user != 0 ]] || fail "the image does not switch to a non-root USER"
grep -q '^VOLUME /var/lib/qprio$' "$dockerfile" || fail "no VOLUME /var/lib/qprio"
grep -q '^EXPOSE 8080$' "$dockerfile" || fail "no EXPOSE 8080"
grep -q '^HEALTHCHECK .*qprio-healthcheck' "$dockerfile" || fail "no HEALTHCHECK running qprio-healthcheck"
grep -q 'QPRIO_LISTEN=0.0.0.0:8080' "$dockerfile" || fail "the image does not listen on 0.0.0.0:8080"

if ((failures)); then
  echo "check-image: $failures problem(s)" >&2
  exit 1
fi
echo "check-image: ok ($copied copied paths exist; runtime packages ${!listed[*]} match ldd of qpriod and qprio)"
