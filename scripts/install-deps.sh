#!/usr/bin/env bash
# Installs every Debian 12 package cdlab needs to build, test and run. Idempotent: safe to run
# again; it only asks apt for what is missing. Used by the README and by .ci/run alike.
#   scripts/install-deps.sh            build, test and run dependencies
#   scripts/install-deps.sh --system   also Docker, docker-compose and debootstrap (system tests)
#   scripts/install-deps.sh --no-interop   without Fast DDS and fastddsgen (a Java program),
#                                      which only tests/interop needs (the docker images)
#   scripts/install-deps.sh --no-browser   without chromium, which only the dashboard's
#                                      browser test needs (the docker images)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  cyclonedds-dev cyclonedds-tools
  libsundials-dev libeigen3-dev libfftw3-dev libboost-math-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libspdlog-dev libsqlite3-dev sqlite3
  libgtest-dev libgmock-dev libbenchmark-dev
  libslicot-dev
  gnuplot-nox iproute2 procps clang-format python3
  python3-jsonschema             # tests/config: shipped scenarios against the scenario JSON Schema
  openssl tcpdump
  parallel                       # GNU parallel: the sharding example of docs/STUDIES.md
  libcpp-httplib-dev libjs-chart.js  # cdlab dashboard: HTTP server, charts (README "Live dashboard")
)
system=0
interop=1
browser=1
for arg in "$@"; do
  case "$arg" in
    --system) system=1 ;;
    --no-interop) interop=0 ;;
    --no-browser) browser=0 ;;
    *) echo "install-deps: unknown option $arg (--system, --no-interop, --no-browser)" >&2; exit 2 ;;
  esac
done
if ((interop)); then
  # A second DDS implementation: tests/interop (ctest -R interop) builds a Fast DDS reader and
  # controller from idl/cdlab.idl with fastddsgen.
  packages+=(libfastrtps-dev fastddsgen)
fi
if ((browser)); then
  # Debian's chromium, headless: e2e_dashboard_chromium drives the dashboard's page with it.
  packages+=(chromium)
fi
if ((system)); then
  # apparmor: dockerd loads its default profile with apparmor_parser on AppArmor kernels.
  packages+=(docker.io docker-compose debootstrap apparmor cgroupfs-mount nftables)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
# Slim Debian images leave out /usr/share/man; the JRE fastddsgen pulls in fails to configure
# without its man1 folder (update-alternatives links a man page there).
$SUDO mkdir -p /usr/share/man/man1
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
