"""Issue 18 item 3: guessing the control token is slowed, per connection and per client address,
and counted in /metrics.

The daemon is bound to 127.0.0.2 (not 127.0.0.1: control needs the token) with a token. Before,
200 wrong `auth` messages on one WebSocket were answered in 0.01 s and the next right token was
taken at once. Now:

- over HTTP, the third wrong bearer token locks the address out: the right token is refused with
  429 and Retry-After until the lock has passed, then accepted;
- a WebSocket that sends 200 wrong tokens gets at most three answers and is then closed;
- from the third wrong token on, every further one doubles the address's lock-out (1 s, 2 s,
  4 s, ...) during which no token is compared, so a guesser reconnecting as fast as it can gets
  only a handful of tokens checked in seconds;
- echotwin_auth_failures_total, _lockouts_total and _refused_locked_total count it.
"""

import json
import os
import socket
import sys
import tempfile
import time
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
from test_console_ws import Ws  # noqa: E402

TOKEN = "bridge-secret-1"
ADDR = "127.0.0.2"
LOCK_S = 1.0  # the first lock-out (server/http_console.hpp TokenGuard::first_lock_s)
GUESS_WINDOW_S = 3.0
# Locks of 1 + 2 s fill the window after the third wrong token: at most two more are compared in
# it (one at the start, one as the 1 s lock ends), five with the three before the first lock.
MAX_CHECKED_IN_WINDOW = 5


def put(port, token):
    req = urllib.request.Request("http://%s:%d/api/settings" % (ADDR, port), data=b'{"gain": 5}', method="PUT",
                                 headers={"Content-Type": "application/json", "Authorization": "Bearer " + token})
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, dict(r.headers)
    except urllib.error.HTTPError as e:
        return e.code, dict(e.headers)


def auth(ws, token, i):
    ws.send_json({"type": "auth", "id": i, "token": token})
    return ws.recv_json("access")


def main():
    try:
        socket.create_connection((ADDR, 9), timeout=0.2).close()
    except ConnectionRefusedError:
        pass
    except OSError as e:
        print("%s is not reachable here (%s); skipped" % (ADDR, e))
        sys.exit(77)
    port = h.free_port()
    with tempfile.TemporaryDirectory() as tmp:
        cfg = os.path.join(tmp, "d.json")
        with open(cfg, "w") as f:
            json.dump({"schema": "echotwin.daemon/1", "control_token": TOKEN}, f)
        with h.Daemon("--config", cfg, "--http", "%s:%d" % (ADDR, port)) as d:
            # HTTP: two wrong tokens are free; the third locks; the right one waits out the lock.
            for _ in range(3):
                assert put(port, "guess-000")[0] == 403
            st, hd = put(port, TOKEN)
            assert st == 429, st
            assert int(hd["Retry-After"]) >= 1, hd
            time.sleep(LOCK_S + 0.2)
            assert put(port, TOKEN)[0] == 200

            # One WebSocket, 200 wrong tokens as fast as it can: three answers, then the close.
            ws = Ws(port, host=ADDR)
            ws.recv_json("hello")
            t0 = time.time()
            for i in range(200):
                try:
                    ws.send_json({"type": "auth", "id": i, "token": "guess-%03d" % i})
                except OSError:
                    break
            answers = 0
            try:
                while True:
                    ws.recv_json("access")
                    answers += 1
            except (ConnectionError, OSError, ValueError, AssertionError):
                pass
            assert answers <= 3, answers
            # Locked now: even the right token is refused, and says for how long.
            ws = Ws(port, host=ADDR)
            ws.recv_json("hello")
            r = auth(ws, TOKEN, 1)
            assert not r["ok"] and "try again" in r["error"], r
            ws.s.close()

            # A guesser reconnecting as fast as it can for a few seconds gets few tokens compared.
            time.sleep(2 * LOCK_S + 0.2)  # the lock the WebSocket's guesses began has run out
            checked, locked, t0 = 0, 0, time.time()
            while time.time() - t0 < GUESS_WINDOW_S:
                ws = Ws(port, host=ADDR)
                ws.recv_json("hello")
                r = auth(ws, "guess-x", 2)
                ws.s.close()
                if r.get("error") == "wrong token":
                    checked += 1
                else:
                    locked += 1
            assert 1 <= checked <= MAX_CHECKED_IN_WINDOW, (checked, locked)
            assert locked > 10, (checked, locked)

            m = d.metrics()
            assert m["echotwin_auth_failures_total"] >= 6 + checked, m["echotwin_auth_failures_total"]
            assert m["echotwin_auth_lockouts_total"] >= 3, m["echotwin_auth_lockouts_total"]
            assert m["echotwin_auth_refused_locked_total"] >= locked, m["echotwin_auth_refused_locked_total"]
            print("ws answers before the close: %d; in %.0f s: %d tokens checked, %d refused unchecked" %
                  (answers, GUESS_WINDOW_S, checked, locked))
    print("test_token_backoff: ok")


if __name__ == "__main__":
    main()
