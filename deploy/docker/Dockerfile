# throng-server in a container (no camera device): docs/operations.md.
#
#   docker build -f deploy/docker/Dockerfile -t throng-server .      # from the repository root
#   docker run --rm -p 7777:7777/tcp -p 7777:7777/udp -p 9100:9100 throng-server
#   docker run --rm throng-server --scene scenes/hall.json --bind 0.0.0.0 --http 9100 --http-bind 0.0.0.0
#
# The build stage installs with the project's only install step and builds the throng-server
# Debian package; the runtime stage installs that package, so the image holds exactly what the
# .deb holds and apt resolves its shared libraries (Depends from dpkg-shlibdeps).

FROM debian:12 AS build
WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN ./deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
# Generic x86-64 (THRONG_NATIVE=OFF): the image runs on other CPUs than the builder's.
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTHRONG_NATIVE=OFF \
      -DTHRONG_BUILD_TESTS=OFF -DTHRONG_BUILD_BENCHMARKS=OFF \
 && cmake --build build --target throng-server throng-vision throng-eval throng-calibrate \
 && cd build && cpack -G DEB -D CPACK_COMPONENTS_ALL=server

FROM debian:12-slim
COPY --from=build /src/build/packages/throng-server_*.deb /tmp/
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends /tmp/throng-server_*.deb \
 && rm -rf /var/lib/apt/lists/* /tmp/*.deb \
 && install -d -o throng -g throng -m 0750 /var/lib/throng
USER throng
WORKDIR /var/lib/throng
# Game port (TCP control, UDP snapshots: the same number) and HTTP (/metrics, /health, spectator).
EXPOSE 7777/tcp 7777/udp 9100/tcp
# /health is 503 only when the simulation has stalled (degraded still serves); bash's /dev/tcp,
# so the image needs no curl.
HEALTHCHECK --interval=10s --timeout=3s --start-period=20s --retries=3 \
  CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/9100 && printf 'GET /health HTTP/1.0\\r\\n\\r\\n' >&3 && head -n1 <&3 | grep -q ' 200 '"]
# The game port must be reachable from outside the container: bind every interface.
ENTRYPOINT ["/usr/bin/throng-server"]
CMD ["--scene", "scenes/plaza.json", "--bind", "0.0.0.0", "--port", "7777", \
     "--http", "9100", "--http-bind", "0.0.0.0"]
