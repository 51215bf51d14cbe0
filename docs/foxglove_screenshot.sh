#!/usr/bin/env bash
# foxglove_screenshot.sh — a PNG of a Foxglove layout opened on an MCAP bag, made with Foxglove
# Studio 1.48.0 (npm @foxglove/studio-base@1.48.0, the last open-source release) in headless
# Chromium (Debian's chromium-headless-shell, unpacked with dpkg -x, no root install), driven by
# Playwright for Python (only as a CDP client: it downloads no browser).
#
#   foxglove_screenshot.sh BAG.mcap LAYOUT.json OUT.png [options]
#     --stamp S        view the bag at the first message on --stamp-topic whose header.stamp >= S s
#                      (default 8; the bag's log times are wall clock, its header stamps sim time)
#     --stamp-topic T  default /tde/tracking_error (any topic with a std_msgs/Header)
#     --offset S       instead: S seconds after the bag's first log time
#     --time RFC3339   instead: this playback (log) time, e.g. 2026-12-20T23:54:02.651Z
#     --size WxH       image size (default 1600x900; the sidebar and its icon bar are hidden)
#     --settle S       seconds to wait after the data has loaded (default 12)
#     --max-kb N       quantize with Pillow when the PNG is larger (default 400)
#   env: SHOT_CACHE (default: ~/.cache/tde-foxglove-screenshot, about 0.8 GB), SHOT_PORT
#        (default: a free port)
#
# docs/figures/foxglove_layout.png is made by it from a lock-step bag (docs/visualization.md):
#   tde-graph --variant afntsm --case 1 --duration 10 --out /tmp/shot/bag
#   docs/foxglove_screenshot.sh /tmp/shot/bag/bag.mcap tde_viz/layouts/tde.foxglove.json \
#       docs/figures/foxglove_layout.png
#
# Network: npm registry (npm pack), the Debian mirror of apt's sources (apt-get download), PyPI
# (pip). It serves on 127.0.0.1 only, the page may reach nothing else (any other request is
# aborted and named), and it ends only the processes it started.
set -euo pipefail

usage() { sed -n 2,25p "$0" >&2; exit 2; }
[ $# -ge 3 ] || usage
BAG=$(readlink -f "$1"); LAYOUT=$(readlink -f "$2"); OUT=$3; shift 3
STAMP=8; STAMP_TOPIC=/tde/tracking_error; OFFSET=; TIME=; SIZE=1600x900; SETTLE=12; MAXKB=400
while [ $# -gt 0 ]; do
  case $1 in
    --stamp) STAMP=$2; shift 2;; --stamp-topic) STAMP_TOPIC=$2; shift 2;;
    --offset) OFFSET=$2; shift 2;; --time) TIME=$2; shift 2;;
    --size) SIZE=$2; shift 2;; --settle) SETTLE=$2; shift 2;; --max-kb) MAXKB=$2; shift 2;;
    *) usage;;
  esac
done
[ -f "$BAG" ] || { echo "no bag: $BAG" >&2; exit 2; }
[ -f "$LAYOUT" ] || { echo "no layout: $LAYOUT" >&2; exit 2; }
case $BAG in *.mcap) ;; *) echo "the bag must be an .mcap file" >&2; exit 2;; esac

CACHE_DIR=${SHOT_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/tde-foxglove-screenshot}
CACHE=$(mkdir -p "$CACHE_DIR" && cd "$CACHE_DIR" && pwd)
log() { echo "[foxglove_screenshot] $*" >&2; }
T0=$(date +%s)

# ---------------------------------------------------------------- 1. npm: studio-base + react 17
mkdir -p "$CACHE/npm"
for spec in @foxglove/studio-base@1.48.0 react@17.0.2 react-dom@17.0.2; do
  name=${spec%@*}; name=${name#@}; name=${name//\//-}; ver=${spec##*@}
  dir="$CACHE/npm/$name-$ver"
  if [ ! -f "$dir/.ok" ]; then
    log "npm pack $spec"
    tgz=$(cd "$CACHE/npm" && npm pack --silent "$spec" | tail -1)
    rm -rf "$dir"; mkdir -p "$dir"; tar -xzf "$CACHE/npm/$tgz" -C "$dir" --strip-components=1
    rm -f "$CACHE/npm/$tgz"; touch "$dir/.ok"
  fi
done
SB="$CACHE/npm/foxglove-studio-base-1.48.0"

# ---------------------------------------------------------------- 2. Debian: chromium-headless-shell
ROOT="$CACHE/chromium-root"; EXE="$ROOT/usr/lib/chromium/chromium-headless-shell"
LIBS="$ROOT/usr/lib/x86_64-linux-gnu:$ROOT/usr/lib/x86_64-linux-gnu/pulseaudio"
if [ ! -f "$ROOT/.ok" ]; then
  mkdir -p "$CACHE/debs" "$ROOT"
  # chromium-headless-shell and, recursively, the first alternative of each Depends that is not
  # installed on this machine (installed packages are not descended into).
  pkgs=$(python3 - <<'EOF'
import subprocess
def installed(p):
    r = subprocess.run(["dpkg-query", "-W", "-f=${Status}", p], capture_output=True, text=True)
    return "ok installed" in r.stdout
todo, seen, out = ["chromium-headless-shell"], set(), []
while todo:
    p = todo.pop()
    if p in seen: continue
    seen.add(p)
    if installed(p): continue
    r = subprocess.run(["apt-cache", "depends", "--no-recommends", "--no-suggests", "--no-conflicts",
                        "--no-breaks", "--no-replaces", "--no-enhances", p], capture_output=True, text=True)
    if r.returncode != 0 or not r.stdout.strip(): continue
    out.append(p); alt = False
    for line in r.stdout.splitlines()[1:]:
        s = line.strip()
        if s.startswith(("Depends:", "PreDepends:", "|Depends:", "|PreDepends:")):
            first = not alt; alt = s.startswith("|")
            dep = s.split(":", 1)[1].strip()
            if first and not dep.startswith("<"): todo.append(dep.split(":")[0])
print(" ".join(out))
EOF
)
  log "apt-get download $pkgs"
  dl() { local rc=0; (cd "$CACHE/debs" && apt-get download $pkgs) >/dev/null 2>"$CACHE/debs/.err" || rc=$?
         grep -v "unsandboxed as root" "$CACHE/debs/.err" >&2 || true; return $rc; }
  if ! dl; then log "apt-get update (package lists missing or stale)"; apt-get update -qq; dl; fi
  for d in "$CACHE"/debs/*.deb; do dpkg -x "$d" "$ROOT"; done
  touch "$ROOT/.ok"
fi
missing=$(LD_LIBRARY_PATH=$LIBS ldd "$EXE" | grep "not found" || true)
[ -z "$missing" ] || { echo "chromium-headless-shell still misses: $missing" >&2; exit 1; }

# ---------------------------------------------------------------- 3. PyPI: playwright, mcap, pillow
VENV="$CACHE/venv"
if [ ! -f "$VENV/.ok" ]; then
  log "venv + pip install playwright mcap mcap-ros2-support pillow"
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q playwright==1.66.1 mcap mcap-ros2-support pillow
  touch "$VENV/.ok"
fi
PY="$VENV/bin/python"

# ---------------------------------------------------------------- 4. the site
SITE=$(mktemp -d "$CACHE/site.XXXXXX")
SERVER_PID=
cleanup() { [ -n "$SERVER_PID" ] && kill "$SERVER_PID" 2>/dev/null || true; rm -rf "$SITE"; }
trap cleanup EXIT
ln -s "$SB/assets" "$SITE/assets"
cp "$CACHE/npm/react-17.0.2/umd/react.production.min.js" "$CACHE/npm/react-dom-17.0.2/umd/react-dom.production.min.js" "$SITE/"
ln -s "$BAG" "$SITE/bag.mcap"
cp "$LAYOUT" "$SITE/layout.json"

cat >"$SITE/index.html" <<'EOF'
<!doctype html>
<html><head><meta charset="utf-8"><title>Foxglove Studio 1.48.0</title>
<style>html,body,#root{margin:0;padding:0;height:100%;width:100%;}</style></head>
<body><div id="root"></div>
<script src="react.production.min.js"></script>
<script src="react-dom.production.min.js"></script>
<script>window.react = window.React; window["react-dom"] = window.ReactDOM;</script>
<script src="assets/index.js"></script>
<script src="main.js"></script>
</body></html>
EOF

# studio-base's UMD bundle puts its exports (App, data source factories, ...) on window. The
# layout is handed to the App as a stored layout "shot", chosen by the deep link's layoutId.
cat >"$SITE/main.js" <<'EOF'
(async () => {
  const layoutData = await (await fetch("layout.json")).json();
  const now = new Date().toISOString();
  const stores = { local: new Map() };
  stores.local.set("shot", { id: "shot", name: "shot", permission: "CREATOR_WRITE",
    baseline: { data: layoutData, savedAt: now }, working: undefined, syncInfo: undefined });
  const ns = (n) => (stores[n] ??= new Map());
  const layoutStorage = {
    async list(n) { return [...ns(n).values()]; },
    async get(n, id) { return ns(n).get(id); },
    async put(n, l) { ns(n).set(l.id, l); return l; },
    async delete(n, id) { ns(n).delete(id); },
    async migrateUnnamespacedLayouts() {},
    async importLayouts() {},
  };
  const cfg = new Map([["colorScheme", "light"]]); const ls = new Map();
  const appConfiguration = {
    get: (k) => cfg.get(k),
    set: async (k, v) => { cfg.set(k, v); (ls.get(k) ?? []).forEach((cb) => cb(v)); },
    addChangeListener: (k, cb) => ls.set(k, [...(ls.get(k) ?? []), cb]),
    removeChangeListener: (k, cb) => ls.set(k, (ls.get(k) ?? []).filter((c) => c !== cb)),
  };
  await waitForFonts();
  await initI18n();
  ReactDOM.render(React.createElement(App, {
    deepLinks: [window.location.href],
    appConfiguration, layoutStorage, extensionLoaders: [],
    dataSources: [new RemoteDataSourceFactory(), new McapLocalDataSourceFactory()],
    enableGlobalCss: true,
  }), document.getElementById("root"));
  window.__studioRendered = true;
})().catch((e) => { console.error("BOOT FAILED", e); document.body.setAttribute("data-boot-error", String(e)); });
EOF

# static files with HTTP Range support (the remote-file source reads the MCAP in ranges)
cat >"$SITE/.serve.py" <<'EOF'
import os, re, sys, http.server, functools
class H(http.server.SimpleHTTPRequestHandler):
    extensions_map = {**http.server.SimpleHTTPRequestHandler.extensions_map, ".wasm": "application/wasm",
                      ".js": "application/javascript", ".mcap": "application/octet-stream"}
    def log_message(self, *a): pass
    def end_headers(self):
        self.send_header("Accept-Ranges", "bytes"); self.send_header("Access-Control-Allow-Origin", "*")
        self.send_header("Access-Control-Expose-Headers", "Accept-Ranges, Content-Range, Content-Length")
        super().end_headers()
    def do_GET(self):
        m = re.match(r"bytes=(\d+)-(\d*)", self.headers.get("Range", ""))
        path = self.translate_path(self.path)
        if not m or not os.path.isfile(path): return super().do_GET()
        size = os.path.getsize(path); a = int(m[1]); b = min(int(m[2]) if m[2] else size - 1, size - 1)
        self.send_response(206); self.send_header("Content-Type", self.guess_type(path))
        self.send_header("Content-Range", f"bytes {a}-{b}/{size}"); self.send_header("Content-Length", str(b - a + 1))
        self.end_headers()
        with open(path, "rb") as f: f.seek(a); self.wfile.write(f.read(b - a + 1))
srv = http.server.ThreadingHTTPServer(("127.0.0.1", int(sys.argv[2])), functools.partial(H, directory=sys.argv[1]))
print(srv.server_address[1], flush=True)
srv.serve_forever()
EOF

# ---------------------------------------------------------------- 5. the playback time
if [ -z "$TIME" ]; then
  TIME=$("$PY" - "$BAG" "$STAMP" "$STAMP_TOPIC" "$OFFSET" <<'EOF'
import sys
from datetime import datetime, timezone
from mcap.reader import make_reader
bag, stamp, topic, offset = sys.argv[1], float(sys.argv[2]), sys.argv[3], sys.argv[4]
def rfc(ns): return datetime.fromtimestamp(ns // 10**9, timezone.utc).strftime("%Y-%m-%dT%H:%M:%S") + ".%09dZ" % (ns % 10**9)
with open(bag, "rb") as f:
    st = make_reader(f).get_summary().statistics
    if offset:
        print(rfc(st.message_start_time + int(float(offset) * 1e9))); sys.exit()
    from mcap_ros2.decoder import DecoderFactory
    f.seek(0)
    for _, _, m, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=[topic]):
        s = msg.header.stamp
        if s.sec + s.nanosec * 1e-9 >= stamp - 1e-9:
            print(rfc(m.log_time), file=sys.stdout)
            print(f"header.stamp {s.sec + s.nanosec * 1e-9:.3f} s on {topic} -> log time {m.log_time}", file=sys.stderr)
            sys.exit()
    sys.exit(f"no message on {topic} with header.stamp >= {stamp}")
EOF
)
fi
log "playback time $TIME"

# ---------------------------------------------------------------- 6. serve and shoot
PORT=${SHOT_PORT:-0}
exec 3< <(exec python3 "$SITE/.serve.py" "$SITE" "$PORT")
SERVER_PID=$!
read -r -t 20 PORT <&3 || { echo "server did not start" >&2; exit 1; }
log "serving $SITE on 127.0.0.1:$PORT (pid $SERVER_PID)"

OUT_ABS=$(readlink -f "$OUT")
LD_LIBRARY_PATH=$LIBS "$PY" - "$EXE" "$PORT" "$TIME" "$SIZE" "$SETTLE" "$OUT_ABS" "$MAXKB" <<'EOF'
import os, sys, time, urllib.parse
from playwright.sync_api import sync_playwright
exe, port, t, size, settle, out, maxkb = sys.argv[1:8]
W, H = (int(v) for v in size.split("x"))
base = f"http://127.0.0.1:{port}"
url = f"{base}/index.html?" + urllib.parse.urlencode(
    {"ds": "remote-file", "ds.url": f"{base}/bag.mcap", "layoutId": "shot", "time": t})
t0 = time.time()
with sync_playwright() as p:
    b = p.chromium.launch(executable_path=exe, headless=True, args=[
        "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run", "--disable-features=Translate,MediaRouter"])
    pg = b.new_page(viewport={"width": W, "height": H})
    blocked = []  # nothing leaves this machine: a request to any other host is aborted and named
    def route(r):
        if r.request.url.startswith(base + "/"):
            return r.continue_()
        blocked.append(r.request.url)
        return r.abort()
    pg.route("**/*", route)
    pg.on("console", lambda m: m.type == "error" and print("  console error:", m.text[:200], file=sys.stderr))
    pg.on("pageerror", lambda e: print("  page error:", str(e)[:200], file=sys.stderr))
    pg.goto(url)
    pg.wait_for_function("window.__studioRendered === true", timeout=120000)
    pg.wait_for_load_state("networkidle", timeout=120000)
    time.sleep(float(settle))
    pg.keyboard.press("Control+b")                          # close the left sidebar (Data source)
    for btn in pg.locator("[aria-label='Dismiss']").all():  # the 3-D panel's "Open settings" hint
        try: btn.click(timeout=2000)
        except Exception: pass
    pg.add_style_tag(content="[class*='-leftNav']{display:none !important}")  # the icon bar
    pg.mouse.move(W - 2, H // 2)                            # no hover tooltips
    time.sleep(4)
    pg.screenshot(path=out)
    b.close()
print(f"  shot after {time.time() - t0:.1f} s", file=sys.stderr)
for u in sorted(set(blocked)):
    print(f"  blocked (not 127.0.0.1): {u[:120]}", file=sys.stderr)
if os.path.getsize(out) > int(maxkb) * 1024:
    from PIL import Image
    Image.open(out).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(out, optimize=True)
print(f"  {out}: {os.path.getsize(out) // 1024} KB", file=sys.stderr)
EOF
log "done in $(( $(date +%s) - T0 )) s"
