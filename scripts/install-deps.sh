#!/usr/bin/env bash
# Installs every Debian 12 package cdlab needs to build, test and run. Idempotent: safe to run
# again; it only asks apt for what is missing. Used by the README and by .ci/run alike.
#   scripts/install-deps.sh            build, test and run dependencies
#   scripts/install-deps.sh --system   also Docker, docker-compose and debootstrap (system tests)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  cyclonedds-dev cyclonedds-tools
  libsundials-dev libeigen3-dev libfftw3-dev libboost-math-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libspdlog-dev libsqlite3-dev sqlite3
  libgtest-dev libgmock-dev libbenchmark-dev
  libslicot-dev
  gnuplot-nox iproute2 procps clang-format python3
  openssl tcpdump
  libfastrtps-dev fastddsgen     # a second DDS implementation: tests/interop (ctest -R interop)
  parallel                       # GNU parallel: the sharding example of docs/STUDIES.md
)
if [[ "${1:-}" == "--system" ]]; then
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
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
