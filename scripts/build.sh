#!/usr/bin/env bash
# Configures and builds cdlab (Release, warnings as errors with --werror) into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
preset=release
[[ "${1:-}" == "--werror" ]] && preset=ci
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"
