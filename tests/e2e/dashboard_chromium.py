#!/usr/bin/env python3
"""End-to-end test of the dashboard in a real browser.

Starts `cdlab run SCENARIO --dashboard=127.0.0.1:0` on loopback and drives Debian's chromium
headless over the DevTools protocol (a WebSocket on loopback; stdlib only, no packages). Checks
that the profile chart's data changes between two reads, clicks Swap with a mouse event at the
button, checks the page shows the acceptance, and checks that the run records the swap at the
sample the page asked for (report.md: "to qpf at k = K", run.sqlite's applied rows). Keeps a
screenshot, OUT/dashboard.png, as the test's artifact.

Usage: dashboard_chromium.py BIN_DIR SOURCE_DIR OUT_DIR DOMAIN
Exit 77 (skipped) when chromium is not installed.
"""
import base64
import json
import os
import re
import shutil
import socket
import sqlite3
import struct
import subprocess
import sys
import time
import urllib.request

BIN, SRC, OUT, DOMAIN = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
CHROMIUM = shutil.which("chromium")
if CHROMIUM is None:
    print("chromium not installed: skipped")
    sys.exit(77)


def scenario_text():
    """paper-5x5-table1 with one long arm and measurement noise (so the profile moves)."""
    toml = open(os.path.join(SRC, "scenarios", "paper-5x5-table1.toml")).read()
    run_at, paper_at = toml.index("\n[run]") + 1, toml.index("\n[paper]") + 1
    run = ("[run]\nduration = 20000.0\nsettle_window = 10.0\nclosed_loop_noise = true\nseed = 1\n\n"
           "[[arms]]\nname = \"svd\"\ncontroller = \"svd\"\nconstraint_set = \"CS-1\"\n\n")
    return toml[:run_at] + run + toml[paper_at:]


class DevTools:
    """The smallest WebSocket client the DevTools protocol needs: text frames, masked."""

    def __init__(self, url):
        m = re.match(r"ws://([^:/]+):(\d+)(/.*)", url)
        host, port, path = m.group(1), int(m.group(2)), m.group(3)
        assert host in ("127.0.0.1", "localhost"), url
        self.s = socket.create_connection((host, port), timeout=30)
        key = base64.b64encode(os.urandom(16)).decode()
        self.s.sendall((f"GET {path} HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                        f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                        "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            head += self.s.recv(1)
        assert b" 101 " in head.split(b"\r\n")[0], head
        self.next_id = 0

    def _send(self, text):
        data = text.encode()
        mask = os.urandom(4)
        n = len(data)
        header = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else
                                  bytes([0x80 | 126]) + struct.pack(">H", n) if n < 65536 else
                                  bytes([0x80 | 127]) + struct.pack(">Q", n))
        self.s.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def _exact(self, n):
        buf = b""
        while len(buf) < n:
            chunk = self.s.recv(n - len(buf))
            if not chunk:
                raise EOFError("DevTools closed the connection")
            buf += chunk
        return buf

    def _receive(self):
        message = b""
        while True:
            b0, b1 = self._exact(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._exact(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._exact(8))[0]
            payload = self._exact(n)
            message += payload
            if b0 & 0x80:
                return message.decode()

    def call(self, method, **params):
        self.next_id += 1
        self._send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            reply = json.loads(self._receive())
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def js(self, expression):
        r = self.call("Runtime.evaluate", expression=expression, returnByValue=True,
                      awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression}: {r['exceptionDetails']}")
        return r["result"].get("value")


def wait(what, predicate, timeout=60.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def main():
    shutil.rmtree(OUT, ignore_errors=True)
    os.makedirs(OUT)
    scenario = os.path.join(OUT, "e2e.toml")
    open(scenario, "w").write(scenario_text())
    partition = f"e2e-{os.getpid()}"
    log = open(os.path.join(OUT, "cdlab.log"), "w+")
    run = subprocess.Popen([os.path.join(BIN, "cdlab"), "run", "--dashboard=127.0.0.1:0",
                            scenario, "--out", os.path.join(OUT, "run"), "--domain", DOMAIN,
                            "--partition", partition],
                           stdout=subprocess.PIPE, stderr=log, text=True)
    browser = None
    try:
        url = None
        for line in run.stdout:
            m = re.match(r"cdlab dashboard: (http://127\.0\.0\.1:\d+/)\s*$", line)
            if m:
                url = m.group(1)
                break
        assert url, "cdlab run --dashboard printed no URL"
        profile_dir = os.path.join(OUT, "chromium-profile")
        # Offline and quiet: no background requests, no first-run pages, no sync or updates.
        browser = subprocess.Popen(
            [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
             "--remote-debugging-address=127.0.0.1", "--remote-debugging-port=0",
             f"--user-data-dir={profile_dir}", "--window-size=1400,1300", "--no-first-run",
             "--no-default-browser-check", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--disable-default-apps",
             "--disable-domain-reliability", "--disable-client-side-phishing-detection",
             "--no-pings", "--disable-extensions", url],
            stdout=subprocess.DEVNULL, stderr=open(os.path.join(OUT, "chromium.log"), "w"))
        port_file = os.path.join(profile_dir, "DevToolsActivePort")
        wait("chromium's DevTools port", lambda: os.path.exists(port_file) and
             len(open(port_file).read().split()) >= 2)
        port = int(open(port_file).read().split()[0])

        def page_target():
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
                pages = [t for t in json.load(r) if t["type"] == "page" and t["url"].startswith(url)]
            return pages[0]["webSocketDebuggerUrl"] if pages else None

        dt = DevTools(wait("the dashboard's page in chromium", page_target))
        # Tolerant while the page loads (the target may still hold about:blank).
        wait("live data on the page",
             lambda: dt.js("(() => { try { return Number(document.getElementById('updates')"
                           ".textContent) > 2 && Chart.getChart('profile-chart').data"
                           ".datasets[0].data.length === 5; } catch (e) { return false; } })()"))
        read = ("JSON.stringify({k: document.getElementById('k').textContent,"
                " y: Chart.getChart('profile-chart').data.datasets[0].data})")
        t0 = time.time()
        first = json.loads(dt.js(read))
        time.sleep(0.5)
        second = json.loads(dt.js(read))
        assert first["y"] != second["y"], f"the profile chart did not change: {first} {second}"
        assert first["k"] != second["k"], (first, second)
        k1, k2 = int(first["k"].split()[0]), int(second["k"].split()[0])
        rate = (k2 - k1) / (time.time() - t0)
        print(f"profile chart: sample {k1} -> {k2} ({rate:.0f} samples/s)")

        # Swap to qpf at a sample 5 s ahead: choose it in the form, then click Swap.
        wait("the controller list", lambda: dt.js(
            "[...document.getElementById('swap-controller').options].some(o => o.value === 'qpf')"))
        now = int(dt.js("document.getElementById('k').textContent").split()[0])
        K = now + max(2000, int(5 * rate))
        assert K + 1000 < 200000, f"the plant runs too fast for the arm: {rate} samples/s"
        dt.js(f"document.getElementById('swap-controller').value = 'qpf';"
              f"document.getElementById('swap-sample').value = '{K}'; true")

        def click(button, what):
            """A mouse click on the button (as a person's), then the answer the page shows."""
            dt.js("document.getElementById('request-result').textContent = ''; true")
            box = dt.js(f"(() => {{ const b = document.getElementById('{button}');"
                        " b.scrollIntoView({block: 'center'}); const r = b.getBoundingClientRect();"
                        " return {x: r.x + r.width / 2, y: r.y + r.height / 2}; })()")
            for kind in ("mousePressed", "mouseReleased"):
                dt.call("Input.dispatchMouseEvent", type=kind, x=box["x"], y=box["y"],
                        button="left", clickCount=1)
            result = wait(what, lambda: dt.js(
                "(() => { const t = document.getElementById('request-result').textContent;"
                " return t.startsWith('accepted') || t.startsWith('refused') ? t : null; })()"), 30)
            print(f"page: {result}")
            return result

        result = click("swap-button", "the swap's answer on the page")
        assert result == f"accepted: swap to qpf at sample {K} of arm svd", result
        wait("the hand-over", lambda: dt.js("document.getElementById('controller').textContent")
             == "qpf", 120)
        time.sleep(1.0)  # a second of the new controller on the charts

        # Pause: the page says where the plant stops and shows it paused; the screenshot is of
        # that moment. Then Resume, and the samples move on.
        result = click("pause-button", "the pause's answer on the page")
        m = re.fullmatch(r"accepted: arm svd pauses before sample (\d+)", result)
        assert m, result
        P = int(m.group(1))
        wait("the plant paused on the page", lambda: dt.js(
            "document.getElementById('plant').textContent.startsWith('paused')"), 60)
        # The plant's "paused" may come before the relay's last frame (up to 100 ms later).
        time.sleep(0.5)
        held = dt.js("document.getElementById('k').textContent")
        time.sleep(1.0)
        assert dt.js("document.getElementById('k').textContent") == held, "k moved while paused"
        assert int(held.split()[0]) < P, (held, P)
        dt.js("window.scrollTo(0, 0); true")
        shot = dt.call("Page.captureScreenshot", format="png")
        open(os.path.join(OUT, "dashboard.png"), "wb").write(base64.b64decode(shot["data"]))
        print(f"screenshot: {os.path.join(OUT, 'dashboard.png')}")
        result = click("resume-button", "the resume's answer on the page")
        assert result == f"accepted: arm svd resumed at sample {P}", result
        wait("samples after the pause", lambda: int(
            dt.js("document.getElementById('k').textContent").split()[0]) > P, 60)
        browser.terminate()
        browser.wait(10)
        browser = None

        rest, _ = run.communicate(timeout=600)
        assert run.returncode == 0, f"cdlab run exited {run.returncode}"
        report = open(os.path.join(OUT, "run", "report.md")).read()
        assert f"to qpf at k = {K}" in report, "report.md does not record the swap at K"
        db = sqlite3.connect(os.path.join(OUT, "run", "run.sqlite"))
        wrong = db.execute("SELECT COUNT(*) FROM applied WHERE arm = 'svd' AND "
                           "controller != CASE WHEN k < ? THEN 'svd' ELSE 'qpf' END", (K,)).fetchone()
        assert wrong[0] == 0, f"{wrong[0]} applied samples not from the expected controller"
        print(f"recorded: swap to qpf at k = {K}")
        events = db.execute("SELECT kind, k FROM event WHERE arm = 'svd' AND kind IN "
                            "('paused', 'resumed') ORDER BY rowid").fetchall()
        assert events == [("paused", P), ("resumed", P)], events
        print(f"recorded: paused and resumed at k = {P}")
        return 0
    finally:
        if browser is not None:
            browser.kill()
        if run.poll() is None:
            run.terminate()
            run.wait(30)


if __name__ == "__main__":
    sys.exit(main())
