# qprio image: qpriod (the daemon) and qprio (the CLI) on Debian 12.
# A thin wrapper over what CI already runs: the build stage uses deploy/install-deps.sh and the
# exact CMake commands of .ci/run, building only the two binaries the image ships (the tests and
# benchmarks would double the build and are not in the image); deploy/check-image.sh (run by the test
# suite) checks that, that every file copied here exists and that deploy/runtime-packages.txt matches
# what the binaries link.

FROM debian:bookworm AS build
WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN ./deploy/install-deps.sh
COPY . .
RUN cmake -S . -B build && cmake --build build -j2 --target qpriod qprio

FROM debian:bookworm-slim
COPY deploy/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && grep -v '^#' /tmp/runtime-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt
RUN useradd --system --uid 10001 --user-group --home-dir /var/lib/qprio --shell /usr/sbin/nologin qprio \
 && install -d -o qprio -g qprio -m 0750 /var/lib/qprio
COPY --from=build /src/build/bin/qpriod /src/build/bin/qprio /usr/local/bin/
COPY deploy/healthcheck.sh /usr/local/bin/qprio-healthcheck
USER qprio
# 0.0.0.0 inside the container: qpriod then refuses to start without QPRIO_TOKEN (or --token-file).
ENV QPRIO_LISTEN=0.0.0.0:8080 \
    QPRIO_DB=/var/lib/qprio/qprio.db
VOLUME /var/lib/qprio
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=10s --retries=3 CMD ["/usr/local/bin/qprio-healthcheck"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/qpriod"]
