#!/usr/bin/env bash
# System test: the docker compose testbed runs paper-5x5 end to end, plain (compose.yaml) and
# with DDS Security (compose.yaml + compose.secure.yaml), and both summary.json files equal that
# of a local loopback run with the same seed (lockstep determinism across containers and a
# docker bridge; the security layer changes no number).
#   compose_test.sh SOURCE_DIR BIN_DIR
# Exit 0 pass, 77 skipped (no docker CLI or engine; the reason is printed), other non-zero fail.
# Steps: reach the engine (as root, start dockerd if none runs, and stop it again at the end),
# make debian:bookworm-slim with docker/make-base-image.sh if missing, build the image, run
# docker/compose.yaml under a unique project name, check, `down -v`; then `cdlab security init`
# into the work folder and the same with compose.secure.yaml, checking also what each container
# mounted (only the shared files and its role's folder, read-only; never ca/) and that it ran
# with --security; always `down -v`. As root with tcpdump, both runs are captured on the compose
# subnet: the plain capture must show the recorded profile values, the secure one none of them.
# Environment: CDLAB_TEST_IMAGE (tag to build, default cdlab:compose-test), CDLAB_NET_PREFIX
# (the compose /24; default the first free 172.30.X.0/24, X from 85).
set -euo pipefail

if (($# != 2)); then
  echo "usage: $0 SOURCE_DIR BIN_DIR" >&2
  exit 2
fi
src="$(cd "$1" && pwd)"
bin="$(cd "$2" && pwd)"
scenario=paper-5x5
seed=1
image="${CDLAB_TEST_IMAGE:-cdlab:compose-test}"

skip() { echo "compose_test: SKIPPED: $*"; exit 77; }
fail() { echo "compose_test: FAILED: $*" >&2; exit 1; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN {printf "%.1f", b - a}'; }

[[ -x "$bin/cdlab" ]] || fail "$bin/cdlab not found (build the project first)"
command -v docker >/dev/null || skip "no docker CLI (apt-get install docker.io docker-compose)"
if command -v docker-compose >/dev/null; then
  compose=(docker-compose)
elif docker compose version >/dev/null 2>&1; then
  compose=(docker compose)
else
  skip "neither docker-compose nor the docker compose plugin is installed"
fi
command -v python3 >/dev/null || skip "python3 is needed to check summary.json"

work="$(mktemp -d /tmp/cdlab-compose-test.XXXXXX)"
project="cdlabtest$$$(date +%s)"
dockerd_pid=""
tcpdump_pid=""
compose_up=0
compose_files=(-f "$src/docker/compose.yaml")
compose_profiles=()
compose_down() {
  "${compose[@]}" -p "$project" "${compose_files[@]}" "${compose_profiles[@]}" down -v --remove-orphans \
    >>"$work/down.log" 2>&1 || { echo "compose_test: down failed:"; cat "$work/down.log"; }
  compose_up=0
}
cleanup() {
  local rc=$?
  if [[ -n "$tcpdump_pid" ]]; then
    kill "$tcpdump_pid" 2>/dev/null || true
    wait "$tcpdump_pid" 2>/dev/null || true
  fi
  if ((compose_up)); then compose_down; fi
  if [[ -n "$dockerd_pid" ]]; then
    kill "$dockerd_pid" 2>/dev/null || true
    wait "$dockerd_pid" 2>/dev/null || true
  fi
  if ((rc == 0 || rc == 77)); then rm -rf "$work"; else echo "compose_test: logs kept in $work"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ---- the engine
if ! docker info >/dev/null 2>&1; then
  if [[ -z "${DOCKER_HOST:-}" && $(id -u) -eq 0 ]] && command -v dockerd >/dev/null; then
    echo "compose_test: no Docker engine running; starting dockerd (log $work/dockerd.log)"
    dockerd >"$work/dockerd.log" 2>&1 &
    dockerd_pid=$!
    for _ in $(seq 60); do
      docker info >/dev/null 2>&1 && break
      kill -0 "$dockerd_pid" 2>/dev/null || break
      sleep 1
    done
    if ! docker info >/dev/null 2>&1; then
      tail -n 20 "$work/dockerd.log"
      skip "dockerd could not be started (log above)"
    fi
  else
    skip "the Docker engine cannot be reached ($(docker info 2>&1 | tail -n 1))"
  fi
fi

# ---- the base image (offline: debootstrap from the host's mirror)
t0=$(now)
if ! docker image inspect debian:bookworm-slim >/dev/null 2>&1; then
  if [[ $(id -u) -eq 0 ]] && command -v debootstrap >/dev/null; then
    "$src/docker/make-base-image.sh" >"$work/base.log" 2>&1 ||
      { tail -n 30 "$work/base.log"; fail "docker/make-base-image.sh"; }
    echo "compose_test: base image debian:bookworm-slim built in $(elapsed "$t0") s"
  elif docker pull debian:bookworm-slim >"$work/base.log" 2>&1; then
    echo "compose_test: base image pulled in $(elapsed "$t0") s"
  else
    skip "no debian:bookworm-slim: cannot pull it and cannot debootstrap (needs root, debootstrap)"
  fi
else
  echo "compose_test: base image debian:bookworm-slim present"
fi

# ---- the cdlab image
t0=$(now)
docker build -f "$src/docker/Dockerfile" -t "$image" --build-arg JOBS="$(nproc)" "$src" \
  >"$work/build.log" 2>&1 || { tail -n 40 "$work/build.log"; fail "docker build"; }
echo "compose_test: image $image built in $(elapsed "$t0") s," \
  "$(docker image inspect -f '{{.Size}}' "$image" | awk '{printf "%.0f MB", $1 / 1e6}')"

# ---- a free private /24 for the compose network
if [[ -z "${CDLAB_NET_PREFIX:-}" ]]; then
  # shellcheck disable=SC2046 # one argument per network id
  used="$(docker network inspect $(docker network ls -q) \
    -f '{{range .IPAM.Config}}{{.Subnet}} {{end}}' 2>/dev/null || true) $(ip -4 route 2>/dev/null || true)"
  for x in $(seq 85 130); do
    if ! grep -q "172\.30\.$x\." <<<"$used"; then CDLAB_NET_PREFIX="172.30.$x"; break; fi
  done
  [[ -n "${CDLAB_NET_PREFIX:-}" ]] || fail "no free 172.30.X.0/24 for the compose network"
fi
export CDLAB_NET_PREFIX

# ---- capturing the compose subnet (root and tcpdump only; the check is skipped otherwise)
capture=0
if [[ $(id -u) -eq 0 ]] && command -v tcpdump >/dev/null; then
  capture=1
else
  echo "compose_test: not root or no tcpdump: the no-plaintext check is skipped"
fi
capture_start() { # NAME
  ((capture)) || return 0
  # -i any sees the bridge and the veths; only this test's subnet (nothing else uses it).
  tcpdump -i any -s 0 -U -B 16384 -Z root -w "$work/$1.pcap" "udp and net $CDLAB_NET_PREFIX.0/24" \
    >"$work/$1.tcpdump.log" 2>&1 &
  tcpdump_pid=$!
  for _ in $(seq 100); do
    grep -q "listening on" "$work/$1.tcpdump.log" && return 0
    sleep 0.2
  done
  cat "$work/$1.tcpdump.log"
  fail "tcpdump did not start"
}
capture_stop() {
  [[ -n "$tcpdump_pid" ]] || return 0
  kill "$tcpdump_pid" 2>/dev/null || true
  wait "$tcpdump_pid" 2>/dev/null || true
  tcpdump_pid=""
}

# ---- the compose runs (the orchestrator writes as the image's user unless we are not root)
if [[ $(id -u) -ne 0 ]]; then
  export CDLAB_UID CDLAB_GID
  CDLAB_UID=$(id -u)
  CDLAB_GID=$(id -g)
fi
export CDLAB_IMAGE="$image" CDLAB_SCENARIO="$scenario" CDLAB_SEED="$seed"
compose_run() { # NAME COMPOSE_FILE...: runs into $work/NAME-runs, logs in $work/NAME.log
  local name=$1 f t0 rc=0
  shift
  compose_files=()
  for f in "$@"; do compose_files+=(-f "$src/docker/$f"); done
  export CDLAB_RUNS_DIR="$work/$name-runs"
  mkdir -p "$CDLAB_RUNS_DIR"
  if [[ $(id -u) -eq 0 ]]; then chown 10001:10001 "$CDLAB_RUNS_DIR"; fi
  echo "compose_test: $name run of $* (project $project on $CDLAB_NET_PREFIX.0/24)"
  capture_start "$name"
  t0=$(now)
  compose_up=1
  timeout 900 "${compose[@]}" -p "$project" "${compose_files[@]}" "${compose_profiles[@]}" up --no-build \
    --abort-on-container-exit --exit-code-from orchestrator >"$work/$name.log" 2>&1 || rc=$?
  echo "compose_test: $name compose run took $(elapsed "$t0") s (exit code $rc)"
  capture_stop
  if ((rc != 0)); then
    tail -n 60 "$work/$name.log"
    fail "$name: docker-compose up exited with $rc"
  fi
}

# The plain run with the dashboard service as well (`--profile dashboard`): from the host, on
# the loopback port compose publishes, it follows the run (two reads differ in arm or sample)
# and refuses a request without the token it printed.
compose_profiles=(--profile dashboard)
CDLAB_DASHBOARD_PORT=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export CDLAB_DASHBOARD_PORT
python3 "$src/tests/system/dashboard_probe.py" "$CDLAB_DASHBOARD_PORT" "$work/dashboard-probe.txt" \
  "$project" >"$work/dashboard-probe.log" 2>&1 &
probe_pid=$!
compose_run plain compose.yaml
probe_rc=0
wait "$probe_pid" || probe_rc=$?
echo "compose_test: dashboard: $(cat "$work/dashboard-probe.txt" 2>/dev/null || echo "no result")"
((probe_rc == 0)) || { cat "$work/dashboard-probe.log"; fail "plain: the dashboard service did not follow the run"; }
compose_down
compose_profiles=()

# ---- the same run on loopback
t0=$(now)
"$bin/cdlab" run "$scenario" --seed "$seed" --out "$work/local" >"$work/local.log" 2>&1 ||
  { tail -n 30 "$work/local.log"; fail "local cdlab run"; }
echo "compose_test: local loopback run took $(elapsed "$t0") s"

# ---- checks of a compose run's folder against the local run (and its capture)
cat >"$work/check.py" <<'EOF'
import array, json, math, os, sqlite3, struct, sys

label, folder, local, scenario, seed, pcap, secure = sys.argv[1:8]
seed, secure = int(seed), secure == "1"
errors = []
def check(ok, what):
    if not ok:
        errors.append(what)

s = json.load(open(os.path.join(folder, "summary.json")))
check(s.get("scenario") == scenario, f"scenario is {s.get('scenario')!r}, expected {scenario!r}")
check(s.get("seed") == seed, f"seed is {s.get('seed')!r}, expected {seed}")
arms = s.get("arms", [])
check(len(arms) == 6, f"{len(arms)} arms, expected 6 (4 identified, 2 oracle)")
kinds = sorted((a.get("controller"), a.get("constraint_set"), a.get("model")) for a in arms)
check(kinds == [("loopshaping", "CS-1", "identified"), ("qpf", "CS-1", "identified"),
                ("qpf", "CS-1", "true"), ("qpf", "CS-2", "identified"), ("qpf", "CS-2", "true"),
                ("svd", "CS-1", "identified")],
      f"arms (controller, constraint set, model) are {kinds}")
for a in arms:
    for key in ("sigma_initial", "sigma_final"):
        v = a.get(key)
        # QPF on the true model without closed-loop noise may cancel the disturbance to rounding.
        zero_ok = key == "sigma_final" and a.get("model") == "true"
        check(isinstance(v, (int, float)) and math.isfinite(v) and (v >= 0 if zero_ok else v > 0),
              f"arm {a.get('name')}: {key} = {v!r} is not a finite positive number")
mu = s.get("designs", {}).get("svd", {}).get("mu_total")
check(isinstance(mu, (int, float)) and 0 < mu < 1, f"designs.svd.mu_total = {mu!r} is not in (0, 1)")
check(os.path.getsize(os.path.join(folder, "report.md")) > 0, "report.md is empty")
svgs = [f for f in os.listdir(os.path.join(folder, "figures")) if f.endswith(".svg")]
check(len(svgs) > 0, "no figures/*.svg (gnuplot in the image)")

# Lockstep: the containers and the loopback run must agree to the last bit.
l = json.load(open(os.path.join(local, "summary.json")))
def diff(a, b, path="summary"):
    if type(a) is not type(b):
        return [f"{path}: {a!r} ({label}) vs {b!r} (local)"]
    if isinstance(a, dict):
        out = [f"{path}.{k}: only in one" for k in sorted(set(a) ^ set(b))]
        for k in sorted(set(a) & set(b)):
            out += diff(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} ({label}) vs {len(b)} (local)"]
        return [e for i, (x, y) in enumerate(zip(a, b)) for e in diff(x, y, f"{path}[{i}]")]
    return [] if a == b else [f"{path}: {a!r} ({label}) vs {b!r} (local)"]
errors += diff(s, l)

# What crossed the bridge: every recorded profile value as the 8 little-endian bytes CDR sends
# on x86-64. A plain run shows most of them (the search works); a secure one none.
if pcap != "-":
    db = sqlite3.connect(f"file:{os.path.join(folder, 'run.sqlite')}?mode=ro", uri=True)
    values = {struct.unpack("<Q", struct.pack("<d", y))[0]
              for (row,) in db.execute("SELECT y FROM profile") for y in json.loads(row) if y != 0.0}
    data = open(pcap, "rb").read()
    # Every 8-byte window of the capture, as little-endian words at each of the 8 offsets (one
    # pass of set lookups per offset; a find() per value would take minutes on 40 MB).
    hits = set()
    for shift in range(8):
        words = array.array("Q")
        words.frombytes(memoryview(data)[shift:shift + (len(data) - shift) // 8 * 8])
        hits |= values.intersection(words)
    found = len(hits)
    print(f"compose_test: {label}: {found} of {len(values)} distinct profile values in "
          f"{len(data)} bytes captured on the compose subnet")
    check(len(values) > 1000, f"only {len(values)} distinct profile values recorded")
    check(len(data) > 100000, f"capture of {len(data)} bytes is too small")
    if secure:
        check(found == 0, f"{found} profile values crossed the bridge in the clear")
    else:
        check(found > len(values) // 2, f"only {found} of {len(values)} values found in the "
              "plain capture: the search does not work")

for a in arms:
    print(f"compose_test: {label}: {a.get('name'):8s} sigma_initial {a.get('sigma_initial'):.4f} "
          f"sigma_final {a.get('sigma_final'):.4f}")
print(f"compose_test: {label}: svd mu {mu}")
if errors:
    print(f"compose_test: {label}: checks failed:\n  " + "\n  ".join(errors), file=sys.stderr)
    sys.exit(1)
print(f"compose_test: {label}: summary.json of the compose run equals the local run's")
EOF
check_run() { # NAME SECURE(0|1)
  local pcap=-
  ((capture)) && pcap="$work/$1.pcap"
  python3 "$work/check.py" "$1" "$work/$1-runs/$scenario" "$work/local" "$scenario" "$seed" \
    "$pcap" "$2" || fail "$1: checks"
}
check_run plain 0

# ---- the secure variant: fresh identities, each container only its role's files
sec="$work/security"
"$bin/cdlab" security init "$sec" >"$work/security-init.log" 2>&1 ||
  { cat "$work/security-init.log"; fail "cdlab security init"; }
# The keys are 0600 and the containers run as CDLAB_UID (10001 as root, else ourselves).
if [[ $(id -u) -eq 0 ]]; then
  chown -R 10001:10001 "$sec"/{plant,identifier,controller,orchestrator}
fi
export CDLAB_SECURITY_DIR="$sec"
compose_run secure compose.yaml compose.secure.yaml

# What each container was given, from the engine; then its log's command line.
for svc in plant identifier svd qpf loopshaping orchestrator; do
  id=$("${compose[@]}" -p "$project" "${compose_files[@]}" ps -q "$svc")
  [[ -n "$id" ]] || fail "secure: no container for $svc"
  docker inspect "$id" >"$work/secure-$svc.inspect.json"
  docker logs "$id" >"$work/secure-$svc.container.log" 2>&1
  grep -q "^cdlab-env: .* --security /security" "$work/secure-$svc.container.log" ||
    fail "secure: $svc did not run with --security /security (log in $work)"
done
python3 - "$work" "$(realpath "$sec")" "$(realpath "$work/secure-runs")" <<'EOF' ||
import json, sys

work, sec, runs = sys.argv[1:4]
roles = {"plant": "plant", "identifier": "identifier", "svd": "controller", "qpf": "controller",
         "loopshaping": "controller", "orchestrator": "orchestrator"}
errors = []
for svc, role in roles.items():
    c = json.load(open(f"{work}/secure-{svc}.inspect.json"))[0]
    got = sorted((m["Source"], m["Destination"], m["RW"]) for m in c["Mounts"])
    want = [(f"{sec}/{f}", f"/security/{f}", False)
            for f in ("identity_ca.pem", "permissions_ca.pem", "governance.p7s", role)]
    if svc == "orchestrator":
        want.append((runs, "/runs", True))
    if got != sorted(want):
        errors.append(f"{svc}: mounts {got}, expected {sorted(want)}")
    if any(m["Source"].startswith(f"{sec}/ca") for m in c["Mounts"]):
        errors.append(f"{svc}: mounts the CA keys")
    cmd = c["Config"]["Cmd"]
    if "--security" not in cmd or cmd[cmd.index("--security") + 1:][:1] != ["/security"]:
        errors.append(f"{svc}: command {cmd} has no --security /security")
    print(f"compose_test: secure: {svc:12s} mounts only the shared files and {role}/ "
          f"(read-only), runs as {c['Config']['User']}")
if errors:
    print("compose_test: secure: container checks failed:\n  " + "\n  ".join(errors),
          file=sys.stderr)
    sys.exit(1)
EOF
  fail "secure: container checks"
check_run secure 1
compose_down
echo "compose_test: PASSED"
