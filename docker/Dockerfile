# echotwin: multi-stage build. Build stage: Debian 12 with the -dev packages; it builds the two
# binaries and the Debian package (cmake/package.cmake, Depends from dpkg-shlibdeps). Runtime stage:
# debian:12-slim with that package installed, so apt brings exactly the libraries the binaries link.
# Not built on the development machine (no Docker engine there); see docker/README.md.

FROM debian:12 AS build
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update && apt-get install -y --no-install-recommends \
      cmake g++ make pkg-config libboost-dev nlohmann-json3-dev libspdlog-dev libcli11-dev \
      libgeographiclib-dev libgdal-dev libsqlite3-dev libpng-dev cyclonedds-dev cyclonedds-tools \
      dpkg-dev file help2man \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# Tests and benchmarks need GoogleTest and run in CI, not in the image build.
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DECHOTWIN_BUILD_TESTS=OFF -DECHOTWIN_BUILD_BENCH=OFF \
    && cmake --build build -j"$(nproc)" \
    && cd build && cpack -G DEB

FROM debian:12-slim AS runtime
ENV DEBIAN_FRONTEND=noninteractive
COPY --from=build /src/build/echotwin_*.deb /tmp/
RUN apt-get update && apt-get install -y --no-install-recommends /tmp/echotwin_*.deb \
    && rm -rf /var/lib/apt/lists/* /tmp/echotwin_*.deb \
    && useradd --system --no-create-home echotwin
COPY docker/healthcheck /usr/local/bin/echotwin-healthcheck
USER echotwin
# Remote control needs a token (viewing never does): ECHOTWIN_CONTROL_TOKEN, or a secret file named
# by ECHOTWIN_CONTROL_TOKEN_FILE (e.g. /run/secrets/echotwin_control_token). Without one, every
# client outside the container may watch but not change the settings.
# UDP 10110 NMEA in, TCP 10110 NMEA out, TCP 10111 echogram (Ping protocol), TCP 8080 console/API.
EXPOSE 10110/udp 10110/tcp 10111/tcp 8080/tcp
HEALTHCHECK --interval=15s --timeout=5s --start-period=20s --retries=3 CMD ["echotwin-healthcheck"]
ENTRYPOINT ["echotwind"]
# In a container the daemon must listen on all interfaces to be reachable from outside it.
CMD ["--nmea-in", "udp://0.0.0.0:10110", "--nmea-out", "tcp://0.0.0.0:10110", "--echogram-out", "tcp://0.0.0.0:10111", "--http", "0.0.0.0:8080"]
