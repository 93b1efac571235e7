"""The browser console end to end: the real echotwind on 127.0.0.1 ports of its own, Debian's
Chromium headless driven by playwright-core (tests/browser/console.test.mjs), the own-ship feed
sent by that script as GGA/HDT over UDP.

This file prepares the fixture (two positions of the embedded synthetic world and the depth under
the transducer at each, from the documented formula in the harness, not from the C++) and a
second daemon running two ships (OWN1, OWN2) for the console's ship selector, installs
the pinned playwright-core with `npm ci` when needed, runs the script with a time limit and keeps
its screenshots under the build dir (build/.../test-output/console/). With
ECHOTWIN_UPDATE_FIGURES=1 it also refreshes docs/figures/console*.png.
"""

import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
from echotwin_harness import BIN, DEFAULT_DRAFT_M, TESTS, Daemon, builtin_depth_m, free_port, to_geo  # noqa: E402

BROWSER_DIR = os.path.join(TESTS, "browser")
REPO = os.path.abspath(os.path.join(TESTS, ".."))


def npm_ci():
    """Installs the locked playwright-core (no browser download: it drives /usr/bin/chromium)."""
    marker = os.path.join(BROWSER_DIR, "node_modules", "playwright-core", "package.json")
    lock = os.path.join(BROWSER_DIR, "package-lock.json")
    if os.path.exists(marker) and os.path.getmtime(marker) >= os.path.getmtime(lock):
        return
    env = dict(os.environ, PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD="1")
    subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=BROWSER_DIR, check=True, timeout=240, env=env)
    os.utime(marker)


def fixture():
    # Deep: the sand slope west of the channel, flat to a few cm over the lever arm.
    deep = to_geo(-1200.0, 0.0)
    # The shoal's peak (docs/scene.md): 6 m below datum, 3.5 m under the transducer.
    shoal = to_geo(800.0, 600.0)
    out = {}
    for name, (lat, lon) in (("deep", deep), ("shoal", shoal)):
        out[name] = {"at": [lat, lon], "depth_below_transducer_m": builtin_depth_m(lat, lon) - DEFAULT_DRAFT_M}
    assert out["shoal"]["depth_below_transducer_m"] < 5.0 < out["deep"]["depth_below_transducer_m"]
    return out


def fleet_config(tmp):
    """Two ships on the embedded scene: ship 0 (OWN1) on the harness's ports, OWN2 on a UDP input of
    its own and no outputs but the console."""
    path = os.path.join(tmp, "fleet.json")
    with open(path, "w") as f:
        json.dump({"schema": "echotwin.daemon/1",
                   "ships": [{"id": "OWN1"},
                             {"id": "OWN2", "nmea_in": "udp://127.0.0.1:%d" % free_port(socket.SOCK_DGRAM),
                              "nmea_out": [], "echogram_out": []}]}, f)
    return path


def main():
    for tool in ("node", "npm"):
        if not shutil.which(tool):
            raise SystemExit("test_console_browser: %s is not installed (scripts/setup)" % tool)
    chromium = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    if not os.path.exists(chromium):
        raise SystemExit("test_console_browser: %s is missing: scripts/setup installs Debian's chromium" % chromium)
    npm_ci()
    shots = os.path.abspath(os.path.join(BIN, "..", "test-output", "console"))
    shutil.rmtree(shots, ignore_errors=True)
    figures = ""
    if os.environ.get("ECHOTWIN_UPDATE_FIGURES") == "1":
        figures = os.path.join(REPO, "docs", "figures")
        os.makedirs(figures, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, Daemon("--logbook", os.path.join(tmp, "logbook.sqlite")) as d, \
            Daemon("--config", fleet_config(tmp)) as fleet:
        env = dict(os.environ,
                   ECHOTWIN_URL="http://127.0.0.1:%d" % d.http_port,
                   ECHOTWIN_FLEET_URL="http://127.0.0.1:%d" % fleet.http_port,
                   ECHOTWIN_UDP_PORT=str(d.udp_port),
                   ECHOTWIN_SHOTS=shots,
                   ECHOTWIN_FIXTURE=json.dumps(fixture()),
                   ECHOTWIN_FIGURES=figures,
                   CHROMIUM=chromium)
        r = subprocess.run(["node", os.path.join(BROWSER_DIR, "console.test.mjs")], env=env, timeout=280)
        alive = d.alive()
        metrics = d.metrics() if alive else {}
    print("screenshots in", shots)
    assert alive, "echotwind died during the browser test"
    assert metrics.get("echotwin_console_clients_total", 0) >= 2, metrics
    assert r.returncode == 0, "browser checks failed (see above)"
    print("test_console_browser: ok")


if __name__ == "__main__":
    main()
