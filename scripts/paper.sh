#!/usr/bin/env bash
# The main job: install dependencies, build, and run the paper's experiments (paper-5x5-table1,
# paper-5x5, blown-film-45) end to end over DDS on this host (loopback only). Prints the sigma
# tables; run folders (reports, figures, SQLite records) land in runs/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
exec build/bin/cdlab run paper-5x5-table1 paper-5x5 blown-film-45 --out runs/paper "$@"
