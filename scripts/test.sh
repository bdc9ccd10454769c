#!/usr/bin/env bash
# Installs dependencies, builds, and runs the whole test suite (ctest). Exits non-zero on any
# failure. Pass --werror to turn warnings into errors (CI does).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh "$@"
preset=release
[[ "${1:-}" == "--werror" ]] && preset=ci
ctest --preset "$preset"
