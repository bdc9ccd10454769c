"""The dashboard service of a compose run, seen from the host (compose_test.sh):
dashboard_probe.py PORT RESULT_FILE PROJECT

Finds the service's container by its compose labels (project PROJECT, service dashboard) and
reads the token from its log, then polls http://127.0.0.1:PORT/state with it every 0.1 s until
two reads of the run (an arm known, a sample seen) differ in arm or sample: the page follows
the run. paper-5x5's arms take a fraction of a second each, so "differ" rather than "the
sample of one arm grew". Then a request without the token must get 401. Writes one line to
RESULT_FILE and exits 0 (followed) or 1 (not within 600 s, or the token was not required)."""
import json, re, subprocess, sys, time, urllib.error, urllib.request

port, out, project = sys.argv[1:4]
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


def token_from_log():
    """The token in the dashboard container's log (docker's own CLI: docker-compose's `logs`
    takes seconds per call, longer than some runs' arms)."""
    ids = subprocess.run(["docker", "ps", "-aq", "--filter",
                          f"label=com.docker.compose.project={project}", "--filter",
                          "label=com.docker.compose.service=dashboard"],
                         capture_output=True, text=True).stdout.split()
    for cid in ids[:1]:
        log = subprocess.run(["docker", "logs", cid], capture_output=True, text=True)
        m = re.search(r"cdlab dashboard: http://0\.0\.0\.0:8080/\?token=([0-9a-f]+)",
                      log.stdout + log.stderr)
        if m:
            return m.group(1)
    return None


token, last, why, seen = None, None, "no token in the dashboard's log", []
while time.time() < deadline:
    if token is None:
        token = token_from_log()
        if token is None:
            time.sleep(0.2)
        continue
    time.sleep(0.1)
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
        why = f"no sample of an arm yet (run {fast.get('run_id')!r}, arm {fast.get('arm')!r})"
        continue
    now = (fast["run_id"], fast["arm"], fast["k"])
    seen.append(f"{now[1]}:{now[2]}")
    if last is None or now == last or now[0] != last[0]:
        why = f"the run did not move on (reads: {', '.join(seen[-5:])})"
        last = now
        continue
    no_token = get("/state")[0]
    if no_token != 401:
        finish(f"FAILED: GET /state without the token answered {no_token}", 1)
    finish(f"ok: run {now[0]}, arm {last[1]} sample {last[2]} then arm {now[1]} sample {now[2]}, "
           f"{fast['profile']['n']} measurements; 401 without the token", 0)
finish(f"FAILED: {why}", 1)
