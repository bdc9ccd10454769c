#!/usr/bin/env python3
"""Does the dashboard slow the loop? (The goal: at most 5% fewer samples per second.)

Runs one lockstep SVD arm of paper-5x5-table1 (the given model, every sample recorded) with
`cdlab run`, alternately plain and with `--dashboard=127.0.0.1:0` plus one page: a client
that reads /events as a browser's EventSource does. Each arm's rate is its AppliedInput rows
over its wall time (from its phase event to the next, as bench_dds_roundtrip's recorded-arm
figure). The pairs alternate their order (plain first, then the dashboard first), so a drift
of the machine's speed during the benchmark falls on both sides. Prints every pair's ratio,
the median of the ratios and the median rate of each. Loopback only.

Usage: bench_dashboard.py BIN_DIR SOURCE_DIR [--runs N] [--samples S] [--domain D]
"""
import argparse
import http.client
import os
import re
import shutil
import sqlite3
import statistics
import subprocess
import tempfile
import threading

p = argparse.ArgumentParser()
p.add_argument("bin")
p.add_argument("src")
p.add_argument("--runs", type=int, default=3)
p.add_argument("--samples", type=int, default=30000)
p.add_argument("--domain", type=int, default=227)
args = p.parse_args()


def scenario_text():
    toml = open(os.path.join(args.src, "scenarios", "paper-5x5-table1.toml")).read()
    run_at, paper_at = toml.index("\n[run]") + 1, toml.index("\n[paper]") + 1
    run = (f"[run]\nduration = {args.samples / 10.0}\nsettle_window = 10.0\n"
           "closed_loop_noise = true\nseed = 1\n\n"
           "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n\n")
    return toml[:run_at] + run + toml[paper_at:]


def read_events(port, stop, counts):
    """A page: reads the event stream until told to stop."""
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    c.request("GET", "/events")
    r = c.getresponse()
    while not stop.is_set():
        line = r.readline()
        if not line:
            break
        if line.startswith(b"event: fast"):
            counts["fast"] += 1
    c.close()


def one_run(work, with_dashboard, index):
    out = os.path.join(work, f"run-{index}")
    argv = [os.path.join(args.bin, "cdlab"), "run"]
    if with_dashboard:
        argv.append("--dashboard=127.0.0.1:0")
    argv += [os.path.join(work, "bench.toml"), "--out", out, "--domain", str(args.domain),
             "--partition", f"bench-dash-{os.getpid()}-{index}"]
    run = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    stop, counts, reader = threading.Event(), {"fast": 0}, None
    for line in run.stdout:
        m = re.match(r"cdlab dashboard: http://127\.0\.0\.1:(\d+)/", line)
        if m:
            reader = threading.Thread(target=read_events, args=(int(m.group(1)), stop, counts))
            reader.start()
            break
        if not with_dashboard:
            break
    run.communicate(timeout=900)
    stop.set()
    if reader:
        reader.join(30)
    assert run.returncode == 0, f"cdlab run exited {run.returncode}"
    db = sqlite3.connect(os.path.join(out, "run.sqlite"))
    seconds = db.execute(
        "SELECT (SELECT min(wall_unix) FROM event WHERE kind = 'phase' AND wall_unix > a.w) - a.w "
        "FROM (SELECT min(wall_unix) AS w FROM event WHERE kind = 'phase' AND arm = 'svd') a"
    ).fetchone()[0]
    samples = db.execute("SELECT count(*) FROM applied WHERE arm = 'svd'").fetchone()[0]
    shutil.rmtree(out)
    return samples / seconds, counts["fast"]


def main():
    work = tempfile.mkdtemp(prefix="cdlab-bench-dashboard-")
    open(os.path.join(work, "bench.toml"), "w").write(scenario_text())
    plain, dash = [], []
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    ratios = []
    for i in range(args.runs):
        results = {}
        for with_dashboard in ((False, True) if i % 2 == 0 else (True, False)):
            results[with_dashboard] = one_run(work, with_dashboard, 2 * i + int(with_dashboard))
        plain.append(results[False][0])
        dash.append(results[True][0])
        ratios.append(dash[-1] / plain[-1])
        print(f"pair {i + 1}: plain {plain[-1]:.0f} samples/s, with the dashboard and one page "
              f"{dash[-1]:.0f} samples/s ({results[True][1]} fast events): ratio "
              f"{ratios[-1]:.3f}", flush=True)
    shutil.rmtree(work)
    p, d, r = statistics.median(plain), statistics.median(dash), statistics.median(ratios)
    print(f"median of {len(ratios)} pair ratios {r:.3f} ({100 * (1 - r):+.1f}% fewer samples "
          f"per second; the issue allows 5%); median rates: plain {p:.0f}, dashboard {d:.0f}")


if __name__ == "__main__":
    main()
