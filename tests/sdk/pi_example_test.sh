#!/usr/bin/env bash
# The out-of-tree PI controller (examples/pi-controller) through the installed SDK:
#   1. cmake --install the build into a temporary prefix;
#   2. configure and build the example against that prefix only (find_package(cdlab));
#   3. `cdlab run` (the installed one) of a scenario with [controllers.pi] command = the
#      example's executable: an arm driven by pi from the start, and a live `cdlab swap --to pi`
#      requested from another process into the QPF arm at sample 200;
#   4. check summary.json: the pi arm reduced the disturbance, the swap landed at sample 200
#      and the samples from there on were applied from pi.
# Usage: pi_example_test.sh SOURCE_DIR BUILD_DIR DOMAIN     exit 0 pass, 1 fail
set -euo pipefail
SRC=${1:?usage: pi_example_test.sh SOURCE_DIR BUILD_DIR DOMAIN}
BUILD=${2:?}
DOMAIN=${3:?}
say() { echo "pi_example_test: $*" >&2; }
fail() { say "FAIL: $*"; exit 1; }

work=$(mktemp -d /tmp/cdlab-pi-XXXXXX)
run_pid=""
cleanup() {
  [[ -n "$run_pid" ]] && kill "$run_pid" 2>/dev/null || true
  if [[ "${CDLAB_PI_KEEP:-0}" == 1 ]]; then say "kept $work"; else rm -rf "$work"; fi
}
trap cleanup EXIT

say "installing into $work/prefix"
cmake --install "$BUILD" --prefix "$work/prefix" >"$work/install.log" 2>&1 || { tail -20 "$work/install.log"; fail "cmake --install"; }
[[ -f "$work/prefix/lib/cmake/cdlab/cdlabConfig.cmake" ]] || fail "no package config installed"

say "building examples/pi-controller against the installed package"
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S "$SRC/examples/pi-controller" -B "$work/pi-build" "${generator[@]}" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >"$work/pi-configure.log" 2>&1 ||
  { tail -30 "$work/pi-configure.log"; fail "configure of the example"; }
cmake --build "$work/pi-build" >"$work/pi-build.log" 2>&1 || { tail -30 "$work/pi-build.log"; fail "build of the example"; }
pi="$work/pi-build/pi-controller"
[[ -x "$pi" ]] || fail "no pi-controller executable"
"$pi" --help >/dev/null || fail "pi-controller --help"
# Its declared settings reach the SDK: the table's schema is closed over them, the reference
# lists them with their bounds.
schema=$("$pi" --settings-schema) || fail "pi-controller --settings-schema"
python3 - "$schema" <<'PY' || fail "pi-controller --settings-schema: not the declared settings"
import json, sys
s = json.loads(sys.argv[1])
assert s["additionalProperties"] is False, s
p = s["properties"]
assert p["detune"]["minimum"] == 1e-3 and p["detune"]["maximum"] == 1.0, p["detune"]
assert p["lambda_factor"]["exclusiveMinimum"] == 0 and p["lambda_factor"]["default"] == 3.0
assert "strength" in p and "gain_path" not in p
PY
"$pi" --settings-doc | grep -qF '| `detune` | number | `1` | [0.001, 1] |' ||
  fail "pi-controller --settings-doc does not list detune"

# paper-5x5 with the given Table 1 model (fast: no bump tests) plus the pi instance.
scenario="$work/pi.toml"
sed -e 's/^name = "paper-5x5-table1"/name = "pi-example"/' "$SRC/scenarios/paper-5x5-table1.toml" |
  awk '/^\[paper/{exit} {print}' >"$scenario"
cat >>"$scenario" <<TOML

[controllers.pi]
command = "$pi"
lambda_factor = 3.0

[[arms]]
name = "pi"
controller = "pi"
constraint_set = "CS-1"
TOML
"$work/prefix/bin/cdlab" check "$scenario" || fail "cdlab check refused the scenario"

partition="pi-example-$$"
say "running the scenario with the installed cdlab (domain $DOMAIN)"
"$work/prefix/bin/cdlab" run "$scenario" --out "$work/run" --domain "$DOMAIN" \
  --partition "$partition" >"$work/run.log" 2>&1 &
run_pid=$!
# A live request from another process: hand arm qpf-cs1 to pi at sample 200.
answer=""
for _ in $(seq 50); do
  if answer=$("$work/prefix/bin/cdlab" swap --to pi --arm qpf-cs1 --at-sample 200 \
      --domain "$DOMAIN" --partition "$partition" --timeout 5 2>&1); then break; fi
  answer=""
  sleep 0.2
done
[[ -n "$answer" ]] || { cat "$work/run.log"; fail "the swap request was not accepted"; }
say "swap answer: $answer"
wait "$run_pid" || { cat "$work/run.log"; tail -20 "$work/run/logs/pi.log" 2>/dev/null; fail "cdlab run failed"; }
run_pid=""

python3 - "$work/run/summary.json" "$work/run/run.sqlite" <<'PY' || fail "summary check"
import json, sqlite3, sys
s = json.load(open(sys.argv[1]))
arms = {a["name"]: a for a in s["arms"]}
pi = arms["pi"]
print(f"pi arm: sigma_initial {pi['sigma_initial']:.4f} -> sigma_final {pi['sigma_final']:.4f}")
assert pi["sigma_final"] < 0.5 * pi["sigma_initial"], "the PI arm did not reduce the disturbance"
assert "pi" in s.get("designs", {}), "no design of pi in summary.json"
db = sqlite3.connect(sys.argv[2])
swaps = db.execute("SELECT k, detail FROM event WHERE arm = 'qpf-cs1' AND kind = 'swap-applied'").fetchall()
print("swap events:", swaps)
assert len(swaps) == 1 and swaps[0][0] == 200, swaps
assert "from pi" in swaps[0][1] and "NOT" not in swaps[0][1], swaps
after = db.execute("SELECT DISTINCT controller FROM applied WHERE arm = 'qpf-cs1' AND k >= 200").fetchall()
before = db.execute("SELECT DISTINCT controller FROM applied WHERE arm = 'qpf-cs1' AND k < 200").fetchall()
assert after == [("pi",)] and before == [("qpf",)], (before, after)
PY
say "PASS"
