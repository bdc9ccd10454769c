#!/usr/bin/env bash
# System test: one cdlab run spread over three "hosts" (network namespaces on a bridge), with
# a live swap requested from another process, must give the same numbers bit for bit as the
# same experiment on one host over loopback with the swap scheduled in the scenario
# (docs/DESIGN.md §2: results depend on scenario and seed only, never on placement or network).
#
#   host A (ns ...-a): cdlab-plant
#   host B (ns ...-b): cdlab-identifier, cdlab-controller (svd, qpf, loopshaping)
#   host C (ns ...-c): cdlab run --attach, cdlab swap
#   switch (ns ...-sw): the bridge; an nftables bridge filter counts (and drops) every frame
#                       that is not IPv4 between the three host addresses or ARP.
#
# Every DDS process is pinned to its veth interface with unicast peers and no multicast.
# Nothing is added to the root namespace; everything is removed on exit, also on failure.
#
# Usage: netns_test.sh SOURCE_DIR BIN_DIR    exit 0 pass, 1 fail, 77 skipped (not root, no netns)
# Environment: CDLAB_NETNS_KEEP=1 keeps the work folder (logs, run folders) after a pass.
set -uo pipefail

SRC=${1:?usage: netns_test.sh SOURCE_DIR BIN_DIR}
BIN=${2:?usage: netns_test.sh SOURCE_DIR BIN_DIR}
SCENARIO="$SRC/scenarios/paper-5x5.toml"
SEED=5
ARM=qpf-cs1
SWAP_K=300       # sample of the swap in the arm ...
SWAP_T=30.0      # ... and its time, t = k Ts with Ts = 0.1 in paper-5x5
DOMAIN=7         # any id works in isolated namespaces; not 0, to exercise the port mapping
STEP_TIMEOUT=300 # seconds for any one process

say() { echo "netns_test: $*" >&2; }
skip() { say "SKIP: $*"; exit 77; }
fail() { say "FAIL: $*"; exit 1; }

[[ $(id -u) -eq 0 ]] || skip "needs root to create network namespaces"
command -v ip >/dev/null || skip "no ip command (iproute2)"
probe="cdlab-probe-$$"
ip netns add "$probe" 2>/dev/null || skip "ip netns does not work here (no CAP_SYS_ADMIN?)"
ip netns del "$probe"
for exe in cdlab cdlab-plant cdlab-identifier cdlab-controller; do
  [[ -x "$BIN/$exe" ]] || fail "$BIN/$exe is missing (build it first)"
done
[[ -f "$SCENARIO" ]] || fail "$SCENARIO is missing"
command -v python3 >/dev/null || fail "python3 is needed to compare the results"
command -v timeout >/dev/null || fail "timeout (coreutils) is needed"

S=$$
NS_A="cdlab-$S-a" NS_B="cdlab-$S-b" NS_C="cdlab-$S-c" NS_SW="cdlab-$S-sw"
NET="10.231.$((RANDOM % 254 + 1))"
A="$NET.1" B="$NET.2" C="$NET.3"
PART="netns-$S"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/cdlab-netns.XXXXXX")
LOGS="$WORK/logs"
mkdir -p "$LOGS"
PIDS=()
CREATED=()
PASSED=0 # set on the last line: any other way out of this script is a failure

cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  ((rc == 0 && !PASSED)) && rc=1
  for p in "${PIDS[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for _ in $(seq 50); do
    local alive=0
    for p in "${PIDS[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    ((alive)) || break
    sleep 0.1
  done
  for p in "${PIDS[@]}"; do kill -KILL "$p" 2>/dev/null; done
  # Anything still inside our namespaces was started by this script (a component whose
  # timeout wrapper died first): end it by its pid.
  for ns in "${CREATED[@]}"; do
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null; done
  done
  wait 2>/dev/null
  # Deleting the switch namespace destroys the bridge and every veth pair with it.
  for ns in "${CREATED[@]}"; do ip netns del "$ns" 2>/dev/null; done
  if ((rc == 0)) && [[ -z "${CDLAB_NETNS_KEEP:-}" ]]; then
    rm -rf "$WORK"
  else
    say "work folder kept: $WORK (logs in $LOGS)"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'say "interrupted"; exit 130' INT TERM

show_logs() {
  for f in "$LOGS"/*.log; do
    [[ -s "$f" ]] || continue
    echo "----- $(basename "$f") (last 15 lines)" >&2
    tail -n 15 "$f" >&2
  done
}

# ------------------------------------------------------------------------------ network
for ns in "$NS_SW" "$NS_A" "$NS_B" "$NS_C"; do
  ip netns add "$ns" || fail "cannot create namespace $ns"
  CREATED+=("$ns")
  # No IPv6: no link-local addresses, router solicitations or MLD reports on the wire.
  ip netns exec "$ns" sysctl -qw net.ipv6.conf.all.disable_ipv6=1 \
    net.ipv6.conf.default.disable_ipv6=1 2>/dev/null || true
  ip -n "$ns" link set lo up || fail "cannot bring up lo in $ns"
done
ip -n "$NS_SW" link add br0 type bridge || fail "cannot create the bridge"
ip -n "$NS_SW" link set br0 up || fail "cannot bring up the bridge"
for h in a b c; do
  ns="cdlab-$S-$h"
  case $h in a) addr=$A ;; b) addr=$B ;; c) addr=$C ;; esac
  # The pair is created in the switch namespace with its host end placed straight into the
  # host namespace, so the root namespace never sees it.
  ip -n "$NS_SW" link add "port-$h" type veth peer name veth0 netns "$ns" ||
    fail "cannot create the veth pair of host $h"
  if ! ip -n "$NS_SW" link set "port-$h" master br0 up ||
    ! ip -n "$ns" addr add "$addr/24" dev veth0 || ! ip -n "$ns" link set veth0 up; then
    fail "cannot set up the veth pair of host $h"
  fi
done

# Only IPv4 between the three host addresses (and ARP to resolve them) may cross the switch;
# anything else is counted and dropped.
FILTER=0
if command -v nft >/dev/null &&
  ip netns exec "$NS_SW" nft -f - <<EOF; then
table bridge cdlab {
  counter allowed {}
  counter other {}
  chain through {
    type filter hook forward priority 0; policy accept;
    ether type arp accept
    ip saddr { $A, $B, $C } ip daddr { $A, $B, $C } counter name allowed accept
    counter name other drop
  }
}
EOF
  FILTER=1
else
  say "warning: no nftables bridge filter (nft missing or unsupported); traffic is not audited"
fi
counter() { ip netns exec "$NS_SW" nft list counter bridge cdlab "$1" | awk '/packets/ {print $2}'; }

if command -v ping >/dev/null; then
  for h in b c; do
    case $h in b) dst=$B ;; c) dst=$C ;; esac
    timeout 10 ip netns exec "$NS_A" ping -c 1 -W 2 "$dst" >/dev/null ||
      fail "host A cannot reach host $h at $dst over the bridge"
  done
fi
say "hosts A=$A (plant) B=$B (identifier, svd, qpf) C=$C (orchestrator); domain $DOMAIN, partition $PART"

# Every process: its own veth, unicast discovery to every host address. The own address is a
# peer too: without multicast, Cyclone finds the other processes of its own host only that way.
dds_args=(--domain "$DOMAIN" --partition "$PART" --dds-interface veth0
  --dds-peer "$A" --dds-peer "$B" --dds-peer "$C")

start() { # start NS NAME EXE ARGS... : a component in the background, with a timeout
  local ns=$1 name=$2
  shift 2
  ip netns exec "$ns" timeout -k 5 "$STEP_TIMEOUT" "$@" >"$LOGS/$name.log" 2>&1 &
  PIDS+=($!)
}

# ------------------------------------------------------------------------------ the spread run
T0=$(date +%s.%N)
start "$NS_A" plant "$BIN/cdlab-plant" "${dds_args[@]}"
start "$NS_B" identifier "$BIN/cdlab-identifier" "${dds_args[@]}"
start "$NS_B" svd "$BIN/cdlab-controller" --controller svd --id svd --strength 20 "${dds_args[@]}"
start "$NS_B" qpf "$BIN/cdlab-controller" --controller qpf --id qpf "${dds_args[@]}"
start "$NS_B" loopshaping "$BIN/cdlab-controller" --controller loopshaping --id loopshaping "${dds_args[@]}"

ip netns exec "$NS_C" timeout -k 5 "$STEP_TIMEOUT" "$BIN/cdlab" run paper-5x5 --attach \
  --seed "$SEED" --out "$WORK/netns" "${dds_args[@]}" --discovery-timeout 30 \
  >"$LOGS/orchestrator.log" 2>&1 &
RUN_PID=$!
PIDS+=("$RUN_PID")
# As soon as the run is up: cdlab swap waits (up to --timeout) for the orchestrator's Status.
ip netns exec "$NS_C" timeout -k 5 120 "$BIN/cdlab" swap --to svd --arm "$ARM" \
  --at-sample "$SWAP_K" --timeout 90 "${dds_args[@]}" >"$LOGS/swap.log" 2>&1 &
SWAP_PID=$!
PIDS+=("$SWAP_PID")

wait "$SWAP_PID"
swap_rc=$?
answer=$(cat "$LOGS/swap.log")
if ((swap_rc != 0)); then
  show_logs
  fail "cdlab swap failed (exit $swap_rc): $answer"
fi
say "swap answer: $answer"
[[ "$answer" == *"swap to svd at sample $SWAP_K of arm $ARM"* ]] ||
  fail "unexpected swap answer: $answer"

wait "$RUN_PID"
run_rc=$?
T1=$(date +%s.%N)
if ((run_rc != 0)); then
  show_logs
  fail "cdlab run --attach over the namespaces failed (exit $run_rc)"
fi

if ((FILTER)); then
  allowed=$(counter allowed) other=$(counter other)
  say "switch: $allowed frames between host addresses, $other other frames (dropped)"
  if ! [[ "$allowed" =~ ^[0-9]+$ ]] || ((allowed == 0)); then fail "no traffic crossed the switch"; fi
  [[ "$other" == 0 ]] || fail "$other frames crossed the switch that are not host-to-host IPv4"
fi

# ------------------------------------------------------------------------------ reference
# The same experiment on one host over loopback, with the swap scheduled in the scenario.
REF_TOML="$WORK/paper-5x5-swap.toml"
awk -v arm="$ARM" -v at="$SWAP_T" '
  { print }
  $0 ~ "^name = \"" arm "\"" { printf "swaps = [{at = %s, to = \"svd\"}]\n", at; n++ }
  END { if (n != 1) exit 1 }' "$SCENARIO" >"$REF_TOML" ||
  fail "cannot find arm $ARM in $SCENARIO to schedule the swap"
timeout -k 5 "$STEP_TIMEOUT" "$BIN/cdlab" check "$REF_TOML" >"$LOGS/check.log" 2>&1 ||
  fail "the reference scenario is invalid: $(cat "$LOGS/check.log")"
T2=$(date +%s.%N)
timeout -k 5 "$STEP_TIMEOUT" "$BIN/cdlab" run "$REF_TOML" --seed "$SEED" --out "$WORK/ref" \
  >"$LOGS/reference.log" 2>&1 || {
  tail -n 20 "$LOGS/reference.log" >&2
  fail "the single-host reference run failed"
}
T3=$(date +%s.%N)

# ------------------------------------------------------------------------------ checks
timeout 60 python3 - "$WORK/netns" "$WORK/ref" "$ARM" "$SWAP_K" <<'EOF' || fail "checks failed (see above)"
import json, sqlite3, sys

netns, ref, arm, K = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
ok = True

def bad(msg):
    global ok
    ok = False
    print("netns_test:   " + msg, file=sys.stderr)

a = open(netns + "/summary.json", "rb").read()
b = open(ref + "/summary.json", "rb").read()
if a != b:
    bad("summary.json differs between the netns run and the single-host reference:")
    def walk(x, y, path):
        if type(x) != type(y):
            bad(f"  {path}: {x!r} vs {y!r}")
        elif isinstance(x, dict):
            for k in sorted(set(x) | set(y)):
                walk(x.get(k), y.get(k), f"{path}.{k}")
        elif isinstance(x, list):
            if len(x) != len(y):
                bad(f"  {path}: length {len(x)} vs {len(y)}")
            for i, (u, v) in enumerate(zip(x, y)):
                walk(u, v, f"{path}[{i}]")
        elif x != y:
            bad(f"  {path}: {x!r} (netns) vs {y!r} (reference)")
    walk(json.loads(a), json.loads(b), "summary")

def swap_record(folder, requested_kind):
    db = sqlite3.connect(folder + "/run.sqlite")
    ev = db.execute("SELECT k, kind, detail FROM event WHERE arm = ? AND kind LIKE 'swap%'",
                    (arm,)).fetchall()
    kinds = {(k, kind) for k, kind, _ in ev}
    if (K, requested_kind) not in kinds:
        bad(f"{folder}: no {requested_kind} event at k = {K} in arm {arm} (events: {ev})")
    applied = [d for k, kind, d in ev if kind == "swap-applied" and k == K]
    if not applied or "applied from svd" not in applied[0] or "NOT" in applied[0]:
        bad(f"{folder}: the swap was not applied by svd at k = {K} (events: {ev})")
    rows = db.execute("SELECT controller, MIN(k), MAX(k), COUNT(*) FROM applied WHERE arm = ? "
                      "GROUP BY controller ORDER BY MIN(k)", (arm,)).fetchall()
    if rows != [("qpf", 0, K - 1, K), ("svd", K, rows[-1][2], rows[-1][2] - K + 1)]:
        bad(f"{folder}: arm {arm} is not qpf on 0..{K - 1} and svd from {K}: {rows}")
    return rows

rows = swap_record(netns, "swap-requested")
swap_record(ref, "swap-scheduled")
report = open(netns + "/report.md").read()
if f"(k = {K}): swap to svd at k = {K}" not in report:
    bad(f"{netns}/report.md does not show the swap at k = {K}")
if ok:
    print(f"netns_test: summary.json identical ({len(a)} bytes); arm {arm}: "
          + ", ".join(f"{c} on k = {lo}..{hi}" for c, lo, hi, _ in rows), file=sys.stderr)
sys.exit(0 if ok else 1)
EOF

secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b - a }'; }
say "PASS: netns run (start to end of cdlab run) $(secs "$T0" "$T1") s, single-host reference $(secs "$T2" "$T3") s"
PASSED=1
