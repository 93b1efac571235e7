# echotwin: multi-stage build. Build stage: Debian 12 with the -dev packages; runtime stage: the
# two binaries and the shared libraries they link. Not built on the development machine (no
# Docker engine there); see docker/README.md.

FROM debian:12 AS build
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update && apt-get install -y --no-install-recommends \
      cmake g++ make pkg-config libboost-dev nlohmann-json3-dev libspdlog-dev libcli11-dev \
      libgeographiclib-dev libgdal-dev libsqlite3-dev libpng-dev libbenchmark-dev cyclonedds-dev cyclonedds-tools \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# Tests and benchmarks need GoogleTest and run in CI, not in the image build.
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DECHOTWIN_BUILD_TESTS=OFF -DECHOTWIN_BUILD_BENCH=OFF \
    && cmake --build build -j"$(nproc)" --target echotwind echotwin

FROM debian:12-slim AS runtime
ENV DEBIAN_FRONTEND=noninteractive
RUN apt-get update && apt-get install -y --no-install-recommends \
      libgdal32 gdal-data libgeographiclib23 libspdlog1.10 libfmt9 libsqlite3-0 libpng16-16 libddsc0debian \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --no-create-home echotwin
COPY --from=build /src/build/bin/echotwind /src/build/bin/echotwin /usr/local/bin/
COPY --from=build /src/scenes /usr/local/share/echotwin/scenes
USER echotwin
# In a container the daemon must listen on all interfaces to be reachable from outside it.
EXPOSE 10110/udp 10110/tcp 8080/tcp
ENTRYPOINT ["echotwind"]
CMD ["--nmea-in", "udp://0.0.0.0:10110", "--nmea-out", "tcp://0.0.0.0:10110", "--http", "0.0.0.0:8080"]
