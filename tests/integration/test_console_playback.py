"""The console's playback bar in a real browser (tests/browser/playback.test.mjs, Debian's
Chromium via playwright-core) against a real echotwind playing a recording (--play --play-paused):
PLAY, the speed menu, PAUSE, the seek slider and back 60 s each change the daemon's playback as
its /api/playback reports, and the bar shows the daemon's position."""

import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
from echotwin_harness import BIN, TESTS, Daemon  # noqa: E402
from test_console_browser import BROWSER_DIR, npm_ci  # noqa: E402
from test_daemon_playback import write_recording  # noqa: E402


def main():
    for tool in ("node", "npm"):
        if not shutil.which(tool):
            raise SystemExit("test_console_playback: %s is not installed (scripts/setup)" % tool)
    chromium = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    if not os.path.exists(chromium):
        raise SystemExit("test_console_playback: %s is missing: scripts/setup installs Debian's chromium" % chromium)
    npm_ci()
    shots = os.path.abspath(os.path.join(BIN, "..", "test-output", "console-playback"))
    with tempfile.TemporaryDirectory() as tmp:
        rec = os.path.join(tmp, "run.rec")
        write_recording(rec)
        with Daemon("--play", rec, "--play-paused") as d:
            st = json.loads(d.http_get("/api/playback"))
            env = dict(os.environ, ECHOTWIN_URL="http://127.0.0.1:%d" % d.http_port, ECHOTWIN_SHOTS=shots,
                       ECHOTWIN_RECORDING=json.dumps({"start_s": st["start_s"], "end_s": st["end_s"]}),
                       CHROMIUM=chromium)
            r = subprocess.run(["node", os.path.join(BROWSER_DIR, "playback.test.mjs")], env=env, timeout=150)
            alive = d.alive()
    assert alive, "echotwind died during the browser test"
    assert r.returncode == 0, "browser checks failed (see above)"
    print("test_console_playback: ok")


if __name__ == "__main__":
    main()
