"""Foxglove Studio opens a bag written by gearbox_sim, with the layouts we ship.

Studio: its last open-source core, the npm package @foxglove/studio-base 1.48.0 (MPL-2.0), whose
prebuilt UMD bundle (assets/index.js, React 17 as externals) tests/peers/js/studio/ mounts as
Studio's web build does; installed by tests/run_all.sh with `npm ci` into target/peer-js. It
runs in Debian's headless Chromium, driven over the DevTools protocol (the `websockets`
client), inside the private network namespace; a small HTTP server with Range requests (what
Studio's remote-file reader needs) serves the page, the bundle, launch_configs/foxglove and
the bag on 127.0.0.1.

For each layout of launch_configs/foxglove, Studio opens the bag of `gearbox_sim simulate
--duration-s 3` at t = 2.5 s (a deep link: ds=remote-file, time) and the test checks what a
person would see: the data source panel lists every topic with its type and the bag's message
count (so Studio read our MCAP summary and ros2msg schemas), every panel of the layout is
there, the Raw Messages and Diagnostics panels show decoded fields, and every plot has drawn
its series (coloured pixels outside the legend). Screenshots go to
target/foxglove-studio/LAYOUT.png.
"""

import base64
import io
import json
import os
import re
import shutil
import subprocess
import threading
import time
import urllib.request
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from ruamel.yaml import YAML
from websockets.sync.client import connect
from conftest import built

REPO = Path(__file__).resolve().parents[2]
PEER_JS = Path(os.environ.get("GEARBOX_PEER_JS", REPO / "target" / "peer-js"))
STUDIO_BASE = PEER_JS / "node_modules" / "@foxglove" / "studio-base"
LAYOUTS = REPO / "launch_configs" / "foxglove"
SHOTS = REPO / "target" / "foxglove-studio"
SEEK = "1970-01-01T00:00:02.500000000Z"  # sim time 2.5 s (the bag starts at 0)
# A drawn series: a flat line with its markers across a plot is over 1500 pixels, an empty
# plot (legend excluded) none.
MIN_SERIES_PIXELS = 500


def gearbox_sim():
    return built("gearbox_sim", "GEARBOX_SIM_BIN")


class Handler(SimpleHTTPRequestHandler):
    """Static files from a few mapped directories, with single-range requests."""

    routes = {}

    def translate_path(self, path):
        path = path.split("?", 1)[0]
        for prefix, target in sorted(self.routes.items(), key=lambda r: -len(r[0])):
            if path == prefix or (prefix.endswith("/") and path.startswith(prefix)):
                rest = path[len(prefix):]
                resolved = (target / rest).resolve() if rest else target
                return str(resolved)
        return str(Path(self.routes["/"]) / "404")

    def send_head(self):
        match = re.fullmatch(r"bytes=(\d+)-(\d*)", self.headers.get("Range", ""))
        path = Path(self.translate_path(self.path))
        if match is None or not path.is_file():
            self._remaining = None
            return super().send_head()
        size = path.stat().st_size
        start = int(match.group(1))
        end = min(int(match.group(2)) if match.group(2) else size - 1, size - 1)
        if start > end:
            self.send_error(416)
            return None
        source = open(path, "rb")
        source.seek(start)
        self.send_response(206)
        self.send_header("Content-Type", self.guess_type(str(path)))
        self.send_header("Content-Range", f"bytes {start}-{end}/{size}")
        self.send_header("Content-Length", str(end - start + 1))
        self.end_headers()
        self._remaining = end - start + 1
        return source

    def copyfile(self, source, outputfile):
        if self._remaining is None:
            return super().copyfile(source, outputfile)
        while self._remaining > 0:
            block = source.read(min(self._remaining, 1 << 16))
            if not block:
                break
            outputfile.write(block)
            self._remaining -= len(block)

    def end_headers(self):
        self.send_header("Accept-Ranges", "bytes")
        super().end_headers()

    def log_message(self, *args):
        pass


class DevTools:
    """The DevTools protocol of one page: calls by id, events ignored."""

    def __init__(self, url):
        self.ws = connect(url, max_size=None, open_timeout=10)
        self.next_id = 0

    def call(self, method, timeout_s=30, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        deadline = time.monotonic() + timeout_s
        while True:
            reply = json.loads(self.ws.recv(timeout=max(0.1, deadline - time.monotonic())))
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True,
                           awaitPromise=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    bag = tmp_path_factory.mktemp("studio") / "bag"
    result = subprocess.run([gearbox_sim(), "simulate", "--duration-s", "3", "--bag", bag],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return bag


@pytest.fixture(scope="module")
def server(bag):
    if not (STUDIO_BASE / "assets" / "index.js").exists():
        pytest.fail(f"{STUDIO_BASE} missing: run the `npm ci` step of tests/run_all.sh")
    routes = {
        "/": REPO / "tests" / "peers" / "js" / "studio",
        "/react.js": PEER_JS / "node_modules" / "react" / "umd" / "react.production.min.js",
        "/react-dom.js": PEER_JS / "node_modules" / "react-dom" / "umd" /
        "react-dom.production.min.js",
        "/assets/": STUDIO_BASE / "assets",
        "/layouts/": LAYOUTS,
        "/bag/": bag,
    }
    handler = type("Routes", (Handler,), {"routes": routes})
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.fail("chromium missing: tests/run_all.sh installs Debian's chromium")
    profile = tmp_path_factory.mktemp("chromium")
    proc = subprocess.Popen(
        [chromium, "--headless", "--no-sandbox", "--remote-debugging-port=0",
         f"--user-data-dir={profile}", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--enable-unsafe-swiftshader",
         "--use-angle=swiftshader", "--window-size=1400,900", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + 30
        while not (port_file.exists() and port_file.read_text().strip()):
            assert proc.poll() is None and time.monotonic() < deadline, "chromium did not start"
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
            targets = json.load(r)
        url = next(t["webSocketDebuggerUrl"] for t in targets if t["type"] == "page")
        devtools = DevTools(url)
        devtools.call("Page.enable")
        devtools.call("Emulation.setDeviceMetricsOverride", width=1400, height=900,
                      deviceScaleFactor=1, mobile=False)
        yield devtools
        devtools.ws.close()
    finally:
        proc.kill()
        proc.wait(timeout=10)


# The panels' tiles (text, rectangle) and, per tile, the rectangles of its legend rows: the
# visible text of each series path, widened to the left over its colour swatch.
TILES_JS = """
[...document.querySelectorAll('.mosaic-tile')].map((tile) => {
  const r = tile.getBoundingClientRect();
  const legend = [];
  const walker = document.createTreeWalker(tile, NodeFilter.SHOW_TEXT);
  for (let node = walker.nextNode(); node; node = walker.nextNode()) {
    if (!/^\\/\\S*[.\\[]/.test(node.textContent.trim())) continue;
    const range = document.createRange();
    range.selectNodeContents(node);
    const b = range.getBoundingClientRect();
    if (b.width > 0 && b.height > 0) legend.push([b.left - 40, b.top - 6, b.right + 6, b.bottom + 6]);
  }
  return { text: tile.innerText, rect: [r.left, r.top, r.right, r.bottom], legend };
})
"""


def series_pixels(image, rect, excluded):
    """Coloured pixels in rect, outside the excluded rectangles (legends): a plot's background,
    grid, axes, labels and playhead are grey; its series (lines and their point markers, in
    shades of the palette) are not."""
    rgb = np.asarray(image, dtype=np.int32)
    coloured = rgb.max(axis=2) - rgb.min(axis=2) > 40
    for left, top, right, bottom in excluded:
        coloured[max(int(top), 0):int(bottom), max(int(left), 0):int(right)] = False
    left, top, right, bottom = (max(int(v), 0) for v in rect)
    return int(coloured[top:bottom, left:right].sum())


def bag_topics(bag):
    info = YAML(typ="safe").load((bag / "metadata.yaml").read_text())
    return [(t["topic_metadata"]["name"], t["topic_metadata"]["type"], t["message_count"])
            for t in info["rosbag2_bagfile_information"]["topics_with_message_count"]]


def panels(layout):
    """(type, title or None) of every panel of a layout."""
    config = json.loads((LAYOUTS / f"{layout}.json").read_text())["configById"]
    return [(key.split("!")[0], value.get("foxglovePanelTitle")) for key, value in config.items()]


# What a decoded message shows at t = 2.5 s, per layout (beyond the panel titles).
DECODED = {
    # The vibration batch due at 2.49995 s: 200 samples at 20 kHz from sample 49 800.
    "vibration": ["sample_rate_hz", "20000", "first_sample_index", "49800"],
    # Both statuses of the DiagnosticArray, with a key of each.
    "diagnostics": ["gear mesh", "driver/accel_y kurtosis", "simulator", "simulated_time_s"],
}


@pytest.mark.parametrize("layout", sorted(p.stem for p in LAYOUTS.glob("*.json")))
def test_studio_opens_the_bag_with_our_layout(page, server, bag, layout):
    url = (f"{server}/index.html?layout={layout}&ds=remote-file"
           f"&ds.url={server}/bag/{next(bag.glob('*.mcap')).name}&time={SEEK}")
    page.call("Page.navigate", url=url)
    topics = bag_topics(bag)
    wanted = [s for name, kind, count in topics for s in (name, kind, f"{count:,}")]
    wanted += [title for _, title in panels(layout) if title] + DECODED.get(layout, [])
    deadline = time.monotonic() + 90
    missing = wanted
    while time.monotonic() < deadline:
        state = page.evaluate("JSON.stringify(window.gearboxStudio || null)")
        state = json.loads(state) if state else None
        if state and state.get("state") == "failed":
            pytest.fail(f"the page failed: {state['error']}")
        text = page.evaluate("document.body ? document.body.innerText : ''") or ""
        missing = [w for w in wanted if w not in text]
        if not missing:
            break
        time.sleep(0.5)
    assert not missing, f"not shown: {missing}"
    plots = [title for kind, title in panels(layout) if kind == "Plot"]
    counts = {}
    while True:
        shot = page.call("Page.captureScreenshot", format="png")
        image = Image.open(io.BytesIO(base64.b64decode(shot["data"]))).convert("RGB")
        tiles = page.evaluate(TILES_JS)
        counts = {}
        for title in plots:
            # The innermost tile of the panel (tiles nest: a split holds its panels).
            tile = min((t for t in tiles if t["text"].startswith(title)),
                       key=lambda t: len(t["text"]))
            # The legend's colour swatches (about 64 pixels each) must not count.
            assert tile["legend"], f"{title}: no legend found"
            counts[title] = series_pixels(image, tile["rect"], tile["legend"])
        if all(n >= MIN_SERIES_PIXELS for n in counts.values()) or time.monotonic() > deadline:
            break
        time.sleep(0.5)
    SHOTS.mkdir(parents=True, exist_ok=True)
    image.save(SHOTS / f"{layout}.png")
    assert all(n >= MIN_SERIES_PIXELS for n in counts.values()), \
        f"plots without series drawn: {counts}"
