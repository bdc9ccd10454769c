#!/usr/bin/env bash
# `cdlab dashboard` from an installed tree (the page's files are installed with
# cdlab): `cmake --install` into a fresh prefix, then the installed `cdlab dashboard` must find
# its page in <prefix>/share/cdlab/dashboard, beside <prefix>/bin, and serve it with Debian's
# Chart.js; its data routes answer before any run is there. Loopback only.
#   dashboard_installed_test.sh BUILD_DIR DOMAIN
set -euo pipefail
(($# == 2)) || { echo "usage: $0 BUILD_DIR DOMAIN" >&2; exit 2; }
build=$1
domain=$2
prefix=$(mktemp -d /tmp/cdlab-installed.XXXXXX)
pid=""
cleanup() {
  [[ -n "$pid" ]] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null
  rm -rf "$prefix"
}
trap cleanup EXIT
cmake --install "$build" --prefix "$prefix" >"$prefix/install.log" 2>&1 ||
  { cat "$prefix/install.log"; echo "FAILED: cmake --install" >&2; exit 1; }
[[ -x "$prefix/bin/cdlab" && -f "$prefix/share/cdlab/dashboard/index.html" ]] ||
  { ls -R "$prefix" | head -50; echo "FAILED: no bin/cdlab or share/cdlab/dashboard" >&2; exit 1; }
"$prefix/bin/cdlab" dashboard --domain "$domain" --partition "installed-$$" \
  --listen 127.0.0.1:0 >"$prefix/dashboard.log" 2>&1 &
pid=$!
python3 - "$prefix/dashboard.log" <<'PY'
import re, sys, time, urllib.request

log = sys.argv[1]
deadline = time.time() + 30
port = None
while port is None and time.time() < deadline:
    m = re.search(r"cdlab dashboard: http://127\.0\.0\.1:(\d+)/", open(log).read())
    port = m and int(m.group(1))
    time.sleep(0.1)
if port is None:
    sys.exit("FAILED: the installed cdlab dashboard printed no URL:\n" + open(log).read())
def get(path):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=10) as r:
        return r.status, r.headers.get("Content-Type", ""), r.read().decode("utf-8", "replace")
checks = {"/": ('<canvas id="profile-chart">', "text/html"),
          "/dashboard.js": ("EventSource", "javascript"),
          "/dashboard.css": ("{", "text/css"),
          "/chart.js": ("Chart", "javascript"),
          "/state": ('"fast"', "application/json")}
for path, (needle, kind) in checks.items():
    status, ctype, body = get(path)
    if status != 200 or needle not in body or kind not in ctype:
        sys.exit(f"FAILED: GET {path}: {status} {ctype}, {len(body)} bytes, {needle!r} "
                 f"{'found' if needle in body else 'missing'}")
    print(f"installed dashboard: GET {path}: {status} {ctype}, {len(body)} bytes")
print("installed dashboard: PASSED")
PY
