#!/usr/bin/env bash
# Regenerates docs/FIDELITY.md and its figures (docs/fidelity/) from a build: the paper's three
# experiments over DDS for one seed, a Monte Carlo study of each, the sweep of the QPF move
# filter alpha on blown-film-45, and the verdicts computed from them by
# scripts/fidelity_report.py. Nothing is typed in by hand: rerun it after any change that can
# move a number.
#
#   scripts/fidelity.sh [--runs N] [--sweep-runs M] [--jobs J] [--out DIR] [--no-build]
#
# Defaults: 200 seeds per Monte Carlo, 50 per sweep value, J = the number of cores, raw outputs
# in runs/fidelity. On 2 cores it takes about 4 minutes. Every DDS process it starts is pinned
# to loopback by cdlab run's defaults.
set -euo pipefail
cd "$(dirname "$0")/.."

runs=200
sweep_runs=50
jobs=$(nproc)
out=runs/fidelity
build=1
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --sweep-runs) sweep_runs=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --no-build) build=0; shift ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    *) echo "fidelity.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

if [ "$build" = 1 ]; then scripts/build.sh; fi
cdlab=build/bin/cdlab
scenarios=(paper-5x5-table1 paper-5x5 blown-film-45)
# The QPF move filter alpha around its default 1 - exp(-Ts/(1.7 theta + tau)) = 0.0364.
alphas=0.02,0.03,0.0364,0.05,0.07,0.1,0.15,0.2

mkdir -p "$out"
echo "fidelity: seed 1 of every scenario over DDS" >&2
"$cdlab" run "${scenarios[@]}" --seed 1 --out "$out/seed1" >"$out/seed1.txt"
for s in "${scenarios[@]}"; do
  echo "fidelity: Monte Carlo of $s, $runs seeds" >&2
  "$cdlab" montecarlo "$s" --runs "$runs" --jobs "$jobs" --quiet --out "$out/$s-mc" >/dev/null
done
echo "fidelity: sweep of controllers.qpf.alpha on blown-film-45, $sweep_runs seeds per value" >&2
"$cdlab" sweep blown-film-45 --set "controllers.qpf.alpha=$alphas" --runs "$sweep_runs" \
  --jobs "$jobs" --quiet --out "$out/alpha-blown-film-45" >/dev/null
echo "fidelity: sweep of controllers.qpf.alpha on paper-5x5-table1, $sweep_runs seeds per value" >&2
"$cdlab" sweep paper-5x5-table1 --set "controllers.qpf.alpha=$alphas" --runs "$sweep_runs" \
  --jobs "$jobs" --quiet --out "$out/alpha-paper-5x5-table1" >/dev/null

# The diagnosis of seed 1 of blown-film-45 at faster move filters: the scenario with
# [controllers.qpf] alpha set (a copy in the output folder), over DDS like the seed-1 runs.
for a in 0.1 0.15; do
  echo "fidelity: blown-film-45 seed 1 with controllers.qpf.alpha = $a" >&2
  sed "/^\[controllers\.qpf\]/a alpha = $a" scenarios/blown-film-45.toml \
    >"$out/blown-film-45-alpha$a.toml"
  "$cdlab" run "$out/blown-film-45-alpha$a.toml" --seed 1 --out "$out/alpha$a-seed1" \
    >"$out/alpha$a-seed1.txt"
done

python3 scripts/fidelity_report.py --runs-dir "$out" --doc docs/FIDELITY.md \
  --figures docs/fidelity --commit "$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
echo "fidelity: wrote docs/FIDELITY.md and docs/fidelity/ (raw outputs in $out)" >&2
