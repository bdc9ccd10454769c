#!/usr/bin/env bash
# Soak benchmark (not part of CI): one long lockstep arm of the blown-film-45 plant (n = 45, SVD
# controller) through the whole pipeline, `cdlab run` and every component as a real process over
# loopback DDS. Every few seconds it writes each process's resident memory (VmRSS) and open file
# descriptors to a CSV, with the latest sample k in the run record, and at the end prints per
# process the growth after warm-up (the last 80% of the arm): the least-squares slope of RSS
# against k, and the change in open fds.
#
#   scripts/soak.sh [--samples N] [--out DIR] [--interval S] [--domain D] [--bin DIR]
#   scripts/soak.sh --samples N --verdict-only CSV     (the verdict on an earlier soak's CSV)
#
# N defaults to 1000000 samples; the run record then takes about 6 GB of disk in DIR. Exit
# code 0 when every process is flat (RSS growth over the window < max(4 MiB, 2%) and no fd
# growth), 1 when one grows, 2 when the run fails.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

samples=1000000
out=/tmp/cdlab-soak
interval=5
domain=64
bin=$root/build/bin
verdict_only=
while [[ $# -gt 0 ]]; do
  case $1 in
    --samples) samples=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --interval) interval=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    --verdict-only) verdict_only=$2; shift 2 ;;
    *) echo "soak.sh: unknown option '$1' (see the header of $0)" >&2; exit 2 ;;
  esac
done
[[ $samples =~ ^[0-9]+$ && $samples -ge 1000 ]] || { echo "soak.sh: --samples must be an integer >= 1000, got '$samples'" >&2; exit 2; }
[[ $interval =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "soak.sh: --interval must be a number of seconds, got '$interval'" >&2; exit 2; }
[[ $domain =~ ^[0-9]+$ && $domain -le 232 ]] || { echo "soak.sh: --domain must be 0..232, got '$domain'" >&2; exit 2; }

# Verdict over the last 80% of the arm (k from 0.2 N to N - 2; the rows after the arm, while
# the report is written, are left out), per process.
verdict() {
  awk -F, -v n="$samples" '
  NR == 1 || $6 == "" || $6 < 0.2 * n || $6 >= n - 1 { next }
  {
    if (!kt0) { kt0 = $1; kk0 = $6 }
    kt1 = $1; kk1 = $6
    p = $2; c[p]++; sx[p] += $6; sy[p] += $4; sxx[p] += $6 * $6; sxy[p] += $6 * $4
    if (!(p in k0)) { k0[p] = $6; r0[p] = $4; f0[p] = $5; fmin[p] = $5; fmax[p] = $5 }
    k1[p] = $6; r1[p] = $4; f1[p] = $5
    if ($5 < fmin[p]) fmin[p] = $5
    if ($5 > fmax[p]) fmax[p] = $5
  }
  END {
    bad = 0
    printf "%-12s %6s %10s %10s %14s %12s %8s %s\n", "process", "points", "rss0_MiB", "rss1_MiB", "KiB/1e5 smp", "window_MiB", "fds", "verdict"
    for (p in c) {
      d = c[p] * sxx[p] - sx[p] * sx[p]
      slope = d > 0 ? (c[p] * sxy[p] - sx[p] * sy[p]) / d : 0   # KiB per sample
      growth = slope * (k1[p] - k0[p])                          # KiB over the window
      limit = 4096; if (0.02 * r0[p] > limit) limit = 0.02 * r0[p]
      flat = c[p] >= 3 && growth < limit && fmax[p] <= f0[p]
      if (!flat) bad = 1
      printf "%-12s %6d %10.1f %10.1f %14.1f %12.1f %3d->%-3d %s\n", p, c[p], r0[p] / 1024, r1[p] / 1024, slope * 1e5, growth / 1024, f0[p], f1[p], (c[p] < 3 ? "TOO FEW POINTS" : flat ? "flat" : "GROWING")
    }
    if (kt1 > kt0) printf "samples/s over the window: %.0f\n", (kk1 - kk0) / (kt1 - kt0)
    exit bad
  }' "$1"
}

if [[ -n $verdict_only ]]; then
  [[ -f $verdict_only ]] || { echo "soak.sh: --verdict-only: no file '$verdict_only'" >&2; exit 2; }
  verdict "$verdict_only" && exit 0 || exit 1
fi
[[ -x $bin/cdlab ]] || { echo "soak.sh: no cdlab in --bin $bin (build first)" >&2; exit 2; }
command -v sqlite3 >/dev/null || { echo "soak.sh: needs the sqlite3 command (scripts/install-deps.sh)" >&2; exit 2; }

mkdir -p "$out"
rm -rf "$out/run"
scenario=$out/soak-45.toml
# blown-film-45 with one SVD arm of `samples` samples (Ts = 0.1 s) and no [paper] section.
awk -v dur="$(awk -v n="$samples" 'BEGIN { printf "%.1f", n / 10 }')" '
  /^\[\[arms\]\]/ { arms++ }
  /^\[paper\]/ { skip = 1 }
  skip || arms > 1 { next }
  /^name = "blown-film-45"/ { print "name = \"soak-45\""; next }
  /^duration *=/ { print "duration = " dur; next }
  { print }' scenarios/blown-film-45.toml >"$scenario"
grep -q '^sample_time = 0.1 ' "$scenario" || { echo "soak.sh: blown-film-45 no longer has Ts = 0.1" >&2; exit 2; }
"$bin/cdlab" check "$scenario" >/dev/null

csv=$out/soak.csv
log=$out/cdlab.log
echo "t_s,process,pid,rss_kb,fds,k" >"$csv"
# Loopback only: cdlab's default network settings (interface lo, peer 127.0.0.1).
"$bin/cdlab" run "$scenario" --out "$out/run" --domain "$domain" >"$log" 2>&1 &
cdlab_pid=$!
start=$(date +%s.%N)
echo "soak.sh: $samples samples at n = 45, cdlab pid $cdlab_pid, CSV $csv"

# The latest k of arm svd in the record (read-only; "" before the arm).
latest_k() {
  sqlite3 -readonly "$out/run/run.sqlite" \
    "PRAGMA busy_timeout=200; SELECT k FROM profile WHERE rowid = (SELECT max(rowid) FROM profile) AND arm = 'svd'" \
    2>/dev/null | tail -1 || true
}

while kill -0 "$cdlab_pid" 2>/dev/null; do
  now=$(date +%s.%N)
  t=$(awk -v a="$start" -v b="$now" 'BEGIN { printf "%.1f", b - a }')
  k=$(latest_k)
  # cdlab and the children it reported ("cdlab: started NAME (pid N)").
  procs="cdlab:$cdlab_pid"
  while read -r name pid; do procs+=" $name:$pid"; done < <(sed -n 's/^cdlab: started \([^ ]*\) (pid \([0-9]*\)).*/\1 \2/p' "$log")
  for p in $procs; do
    name=${p%%:*} pid=${p##*:}
    rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || true)
    [[ -n $rss ]] || continue
    fds=$(find "/proc/$pid/fd" -mindepth 1 -maxdepth 1 2>/dev/null | wc -l) || continue  # exited
    echo "$t,$name,$pid,$rss,$fds,$k" >>"$csv"
  done
  sleep "$interval"
done
set +e
wait "$cdlab_pid"
rc=$?
set -e
elapsed=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.0f", b - a }')
if [[ $rc -ne 0 ]]; then
  echo "soak.sh: cdlab run failed (exit code $rc) after ${elapsed}s; its log: $log" >&2
  tail -5 "$log" >&2
  exit 2
fi
echo "soak.sh: finished in ${elapsed}s; record $(du -h "$out/run/run.sqlite" | cut -f1)"

verdict "$csv" && verdict=0 || verdict=1
echo "soak.sh: $( [[ $verdict -eq 0 ]] && echo "every process flat after warm-up" || echo "growth after warm-up (see above)" ); CSV $csv"
exit "$verdict"
