# ECASO planner service. Two stages on debian:bookworm-slim:
#   builder  installs the build dependencies with scripts/install-deps --build (the one dependency
#            list), builds Release without benchmarks, runs ctest, and works out the runtime
#            packages from `ldd build/ecaso`
#   runtime  only those runtime packages (libsqlite3-0, for the session store, among them; + the
#            PLplot cairo driver and DejaVu fonts, which are loaded at run time and so invisible
#            to ldd, + curl for the HEALTHCHECK), non-root.
#            The font's path is fixed when the builder configures (render/CMakeLists.txt asks
#            fontconfig's fc-match); fonts-dejavu-core puts the font at that same path here.
# Build:  docker build -t ecaso .      (or: podman build --format docker -t ecaso .)
# Run:    docker run --rm -p 127.0.0.1:8080:8080 -v ecaso-state:/var/lib/ecaso ecaso
#         (live sessions are kept in /var/lib/ecaso/ecaso-sessions.db: on a volume they survive
#         the container's restart or replacement)
#         curl -s -H 'Content-Type: application/json' --data-binary @examples/paper-8uav.json \
#           http://127.0.0.1:8080/v1/missions
# scripts/container-test builds and runs this file for real with podman.

FROM debian:bookworm-slim AS builder
ARG DEBIAN_FRONTEND=noninteractive
WORKDIR /src
# The dependency list alone first, so that its layer survives source changes in cached builds.
COPY scripts/install-deps scripts/install-deps
RUN scripts/install-deps --build && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DECASO_BUILD_BENCH=OFF -DECASO_BROWSER_TESTS=OFF \
 && cmake --build build -j2
RUN ctest --test-dir build --output-on-failure
# The Debian packages that own every shared library build/ecaso loads (ldd: direct and indirect).
# Paths are tried as printed and resolved, with and without /usr (merged /usr; alternatives symlinks).
RUN build/ecaso --help >/dev/null && mkdir -p examples \
 && for lib in $(ldd build/ecaso | awk '$2 == "=>" && $3 ~ /^\// { print $3 } $1 ~ /^\// { print $1 }'); do \
      owner=; \
      for p in "$lib" "$(readlink -f "$lib")"; do \
        for q in "$p" "${p#/usr}" "/usr$p"; do owner=$(dpkg -S "$q" 2>/dev/null) && break 2; done; \
      done; \
      [ -n "$owner" ] || { echo "no Debian package owns $lib" >&2; exit 1; }; \
      echo "$owner" >>/tmp/owners; \
    done \
 && sed 's/: .*//' /tmp/owners | tr ',' '\n' | sed 's/:.*//; s/[[:space:]]//g' | grep -v -- '-dev$' \
      | sort -u >/runtime-packages \
 && echo "runtime packages:" $(cat /runtime-packages)

FROM debian:bookworm-slim
ARG DEBIAN_FRONTEND=noninteractive
COPY --from=builder /runtime-packages /usr/local/share/ecaso/runtime-packages
RUN apt-get update -q \
 && xargs -a /usr/local/share/ecaso/runtime-packages \
      apt-get install -y -q --no-install-recommends plplot-driver-cairo fonts-dejavu-core curl \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/log/apt /var/log/dpkg.log \
 && useradd --system --uid 10001 --user-group --create-home --home-dir /home/ecaso \
      --shell /usr/sbin/nologin ecaso \
 && install -d -o 10001 -g 10001 -m 0750 /var/lib/ecaso
COPY --from=builder /src/build/ecaso /usr/local/bin/ecaso
COPY --from=builder /src/examples /usr/local/share/ecaso/examples
# Fail the image build, not the first request, if a shared library is missing.
RUN ! ldd /usr/local/bin/ecaso | grep 'not found' && ecaso --help >/dev/null

USER 10001:10001
# The working directory holds the session store (ecaso serve --session-store, default
# ecaso-sessions.db here); a named volume mounted on it starts with this owner.
WORKDIR /var/lib/ecaso
VOLUME ["/var/lib/ecaso"]
EXPOSE 8080
STOPSIGNAL SIGTERM
HEALTHCHECK --interval=15s --timeout=3s --start-period=10s --retries=3 \
  CMD ["curl", "-fsS", "-o", "/dev/null", "http://127.0.0.1:8080/v1/health"]
ENTRYPOINT ["ecaso", "serve", "--host", "0.0.0.0"]
CMD []
