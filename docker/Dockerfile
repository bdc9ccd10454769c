# cdlab image: every component (cdlab-plant, cdlab-identifier, cdlab-controller) and the
# orchestrator `cdlab` with the shipped scenarios, on Debian 12 slim, run as a non-root user.
# Build from the repository root:   docker build -f docker/Dockerfile -t cdlab .
# Offline (no registry): docker/make-base-image.sh first provides debian:bookworm-slim.
ARG BASE_IMAGE=debian:bookworm-slim

# ---- build: the project's own dependency script, a Release build without tests/benchmarks
FROM ${BASE_IMAGE} AS build
COPY scripts/install-deps.sh /src/scripts/install-deps.sh
RUN /src/scripts/install-deps.sh --no-interop --no-browser && rm -rf /var/lib/apt/lists/*
COPY . /src
ARG JOBS=2
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCDLAB_BUILD_TESTS=OFF -DCDLAB_BUILD_BENCHMARKS=OFF -DCMAKE_INSTALL_PREFIX=/opt/cdlab \
 && cmake --build /build -j"${JOBS}" \
 && cmake --install /build --strip \
 && install -m 0755 -s /build/bin/cdlab /build/bin/cdlab-plant /build/bin/cdlab-identifier \
      /build/bin/cdlab-controller /opt/cdlab/bin/
# The Debian packages the executables link against (from their own ldd), so the runtime stage
# installs exactly those and follows any library the code starts to use.
RUN set -eu; out=/opt/cdlab/share/cdlab/runtime-packages.txt; : >"$out.tmp"; \
    for lib in $(ldd /opt/cdlab/bin/* | awk '/=> \// {print $3}' | sort -u); do \
      pkg=""; \
      for cand in "$lib" "$(readlink -f "$lib")" "${lib#/usr}" "/usr${lib}"; do \
        pkg=$(dpkg -S "$cand" 2>/dev/null | head -n1 | cut -d: -f1) && [ -n "$pkg" ] && break; \
      done; \
      [ -n "$pkg" ] || { echo "no package owns $lib" >&2; exit 1; }; \
      echo "$pkg" >>"$out.tmp"; \
    done; \
    sort -u "$out.tmp" >"$out"; rm "$out.tmp"; echo "runtime packages:"; cat "$out"

# ---- runtime: the executables, their shared libraries, gnuplot for the report figures,
# Chart.js for `cdlab dashboard`'s page
# libddsc0debian is named as well: `--security` dlopens its DDS Security plugins
# (libdds_security_{auth,ac,crypto}.so), which ldd of the executables cannot see; the build
# fails here if the package stops shipping them or they miss a library.
FROM ${BASE_IMAGE}
COPY --from=build /opt/cdlab /opt/cdlab
COPY docker/cdlab-env.sh /opt/cdlab/bin/cdlab-env
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      $(cat /opt/cdlab/share/cdlab/runtime-packages.txt) libddsc0debian gnuplot-nox libjs-chart.js \
 && rm -rf /var/lib/apt/lists/* \
 && ! ldd /opt/cdlab/bin/* | grep -q "not found" \
 && plugins=$(dpkg -L libddsc0debian | grep -E '/libdds_security_(auth|ac|crypto)[.]so$') \
 && [ "$(echo "$plugins" | wc -l)" -eq 3 ] \
 && ! ldd $plugins | grep -q "not found" \
 && test -f /usr/share/javascript/chart.js/chart.min.js \
 && groupadd --gid 10001 cdlab \
 && useradd --uid 10001 --gid cdlab --create-home --home-dir /home/cdlab cdlab \
 && mkdir -p /runs && chown cdlab:cdlab /runs
ENV PATH=/opt/cdlab/bin:$PATH
USER cdlab
WORKDIR /home/cdlab
# The compose file names the command of each service; alone, the image lists its scenarios.
CMD ["cdlab", "scenarios"]
