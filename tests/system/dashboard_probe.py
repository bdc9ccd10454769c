"""The dashboard service of a compose run, seen from the host (compose_test.sh):
dashboard_probe.py PORT RESULT_FILE COMPOSE_COMMAND...

Reads the token from the service's log (`COMPOSE_COMMAND logs dashboard`), then polls
http://127.0.0.1:PORT/state with it until an arm is running and its sample moves on between
two reads; then a request without the token must get 401. Writes one line to RESULT_FILE and
exits 0 (followed) or 1 (not within 600 s, or the token was not required)."""
import json, re, subprocess, sys, time, urllib.error, urllib.request

port, out, compose = sys.argv[1], sys.argv[2], sys.argv[3:]
deadline = time.time() + 600


def get(path, token=None):
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}")
    if token:
        req.add_header("Authorization", "Bearer " + token)
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def finish(line, code):
    with open(out, "w") as f:
        f.write(line + "\n")
    sys.exit(code)


token, last, why = None, None, "no token in the dashboard's log"
while time.time() < deadline:
    time.sleep(0.5)
    if token is None:
        logs = subprocess.run(compose + ["logs", "--no-color", "dashboard"],
                              capture_output=True, text=True).stdout
        m = re.search(r"cdlab dashboard: http://0\.0\.0\.0:8080/\?token=([0-9a-f]+)", logs)
        if not m:
            continue
        token = m.group(1)
    try:
        status, body = get("/state", token)
    except OSError as e:
        why = f"GET /state: {e}"
        continue
    if status != 200:
        why = f"GET /state: HTTP {status}"
        continue
    fast = json.loads(body)["fast"]
    if not fast.get("run_id") or not fast.get("arm") or not isinstance(fast.get("k"), int):
        why = f"no arm running yet (run {fast.get('run_id')!r}, arm {fast.get('arm')!r})"
        continue
    if last is None or last["arm"] != fast["arm"] or fast["k"] <= last["k"]:
        why = "the sample did not move on" if last is not None else why
        last = fast
        continue
    no_token = get("/state")[0]
    if no_token != 401:
        finish(f"FAILED: GET /state without the token answered {no_token}", 1)
    finish(f"ok: run {fast['run_id']}, arm {fast['arm']}, sample {last['k']} then {fast['k']}, "
           f"{fast['profile']['n']} measurements; 401 without the token", 0)
finish(f"FAILED: {why}", 1)
