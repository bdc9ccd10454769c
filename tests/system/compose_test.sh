#!/usr/bin/env bash
# System test: the docker compose testbed runs paper-5x5 end to end, and its summary.json
# equals that of a local loopback run with the same seed (lockstep determinism across
# containers and a docker bridge).
#   compose_test.sh SOURCE_DIR BIN_DIR
# Exit 0 pass, 77 skipped (no docker CLI or engine; the reason is printed), other non-zero fail.
# Steps: reach the engine (as root, start dockerd if none runs, and stop it again at the end),
# make debian:bookworm-slim with docker/make-base-image.sh if missing, build the image, run
# docker/compose.yaml under a unique project name, check, always `down -v`.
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
compose_up=0
compose_file="$src/docker/compose.yaml"
cleanup() {
  local rc=$?
  if ((compose_up)); then
    "${compose[@]}" -p "$project" -f "$compose_file" down -v --remove-orphans \
      >"$work/down.log" 2>&1 || { echo "compose_test: down failed:"; cat "$work/down.log"; }
  fi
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

# ---- the compose run (the orchestrator writes as the image's user unless we are not root)
runs="$work/runs"
mkdir -p "$runs"
if [[ $(id -u) -eq 0 ]]; then
  chown 10001:10001 "$runs"
else
  export CDLAB_UID CDLAB_GID
  CDLAB_UID=$(id -u)
  CDLAB_GID=$(id -g)
fi
export CDLAB_IMAGE="$image" CDLAB_RUNS_DIR="$runs" CDLAB_SCENARIO="$scenario" CDLAB_SEED="$seed"
echo "compose_test: project $project on $CDLAB_NET_PREFIX.0/24"
t0=$(now)
rc=0
compose_up=1
timeout 900 "${compose[@]}" -p "$project" -f "$compose_file" up --no-build \
  --abort-on-container-exit --exit-code-from orchestrator >"$work/compose.log" 2>&1 || rc=$?
echo "compose_test: compose run took $(elapsed "$t0") s (exit code $rc)"
if ((rc != 0)); then
  tail -n 60 "$work/compose.log"
  fail "docker-compose up exited with $rc"
fi

# ---- the same run on loopback
t0=$(now)
"$bin/cdlab" run "$scenario" --seed "$seed" --out "$work/local" >"$work/local.log" 2>&1 ||
  { tail -n 30 "$work/local.log"; fail "local cdlab run"; }
echo "compose_test: local loopback run took $(elapsed "$t0") s"

# ---- checks
python3 - "$runs/$scenario" "$work/local" "$scenario" "$seed" <<'EOF'
import json, math, os, sys

folder, local, scenario, seed = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
errors = []
def check(ok, what):
    if not ok:
        errors.append(what)

s = json.load(open(os.path.join(folder, "summary.json")))
check(s.get("scenario") == scenario, f"scenario is {s.get('scenario')!r}, expected {scenario!r}")
check(s.get("seed") == seed, f"seed is {s.get('seed')!r}, expected {seed}")
arms = s.get("arms", [])
check(len(arms) == 4, f"{len(arms)} arms, expected 4")
kinds = sorted((a.get("controller"), a.get("constraint_set")) for a in arms)
check(kinds == [("loopshaping", "CS-1"), ("qpf", "CS-1"), ("qpf", "CS-2"), ("svd", "CS-1")],
      f"arms (controller, constraint set) are {kinds}")
for a in arms:
    for key in ("sigma_initial", "sigma_final"):
        v = a.get(key)
        check(isinstance(v, (int, float)) and math.isfinite(v) and v > 0,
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
        return [f"{path}: {a!r} (compose) vs {b!r} (local)"]
    if isinstance(a, dict):
        out = [f"{path}.{k}: only in one" for k in sorted(set(a) ^ set(b))]
        for k in sorted(set(a) & set(b)):
            out += diff(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} (compose) vs {len(b)} (local)"]
        return [e for i, (x, y) in enumerate(zip(a, b)) for e in diff(x, y, f"{path}[{i}]")]
    return [] if a == b else [f"{path}: {a!r} (compose) vs {b!r} (local)"]
errors += diff(s, l)

for a in arms:
    print(f"compose_test: {a.get('name'):8s} sigma_initial {a.get('sigma_initial'):.4f} "
          f"sigma_final {a.get('sigma_final'):.4f}")
print(f"compose_test: svd mu {mu}")
if errors:
    print("compose_test: summary.json checks failed:\n  " + "\n  ".join(errors), file=sys.stderr)
    sys.exit(1)
print("compose_test: summary.json of the compose run equals the local run's")
EOF
echo "compose_test: PASSED"
