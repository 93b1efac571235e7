"""Issue 18 item 1: where a request comes from. The daemon on its default bind (127.0.0.1) lets its
own console control without a token, and only it:

- a WebSocket to /ws from a foreign page (Origin: http://evil.example) is refused before the
  upgrade, so it can neither watch nor set gain 1 / ping_enabled false;
- a cross-site "simple" POST /api/playback (Content-Type: text/plain, which a browser sends without
  a CORS preflight) is refused with 415, whatever its Origin, and the playback stays as it was;
- a PUT /api/settings whose Host names another site (DNS rebinding: evil.example resolving to
  127.0.0.1, so its Origin is "same-origin" to the browser) is refused by its Host;
- a CORS preflight from a foreign page is refused; one from an allow-listed origin
  (http_allowed_origins) is answered, and that origin needs the token even on 127.0.0.1;
- bound to 127.0.0.2 (loopback, but not 127.0.0.1 or ::1) without a token the daemon is
  view-only: it says so in its log, /api/state and the console's hello, and refuses PUT and WS
  control.

Every refusal changes nothing (the settings are read back) and is counted in /metrics.
"""

import json
import os
import socket
import sys
import tempfile
import time
import unittest
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
from test_console_ws import Ws  # noqa: E402
from test_daemon_playback import write_recording  # noqa: E402

EVIL = "http://evil.example"
TOKEN = "bridge-secret-1"


def request(port, method, path, body=None, headers=None, host="127.0.0.1"):
    """(status, headers, body text); raw headers as given (urllib would add its own Content-Type)."""
    data = body if body is None or isinstance(body, bytes) else json.dumps(body).encode()
    req = urllib.request.Request("http://%s:%d%s" % (host, port, path), data=data, method=method)
    for k, v in (headers or {}).items():
        req.add_unredirected_header(k, v)
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, dict(r.headers), r.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, dict(e.headers), e.read().decode()


def raw(port, text):
    """Sends a raw request, returns (status, whole answer)."""
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(text.encode())
        out = b""
        while True:
            try:
                chunk = s.recv(65536)
            except socket.timeout:
                break
            if not chunk:
                break
            out += chunk
            if b"\r\n\r\n" in out:
                head, _, rest = out.partition(b"\r\n\r\n")
                n = [int(line.split(b":")[1]) for line in head.split(b"\r\n") if line.lower().startswith(b"content-length:")]
                if n and len(rest) >= n[0]:
                    break
        return int(out.split(b" ", 2)[1]), out.decode(errors="replace")


def settings(d):
    return json.loads(d.http_get("/api/settings"))


class Origins(unittest.TestCase):
    def test_foreign_pages_cannot_drive_the_sounder_on_the_default_bind(self):
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "d.json")
            with open(cfg, "w") as f:
                json.dump({"schema": "echotwin.daemon/1", "http_allowed_origins": ["https://ecdis.example:8443"]}, f)
            with h.Daemon("--config", cfg) as d:
                p = d.http_port
                before = settings(d)
                own = "http://127.0.0.1:%d" % p

                # A foreign page's WebSocket: refused before the upgrade, so no set reaches the device.
                ws = Ws(p, headers={"Origin": EVIL})
                self.assertEqual(ws.status, 403)
                ws.s.close()
                # The console's own page: upgraded, with control (no token on 127.0.0.1).
                ws = Ws(p, headers={"Origin": own})
                self.assertEqual(ws.status, 101)
                hello = ws.recv_json("hello")
                self.assertTrue(hello["control"])
                self.assertEqual(hello["access"], "open")
                ws.s.close()

                # A foreign page's PUT (had it got past the preflight) and a rebinding Host.
                st, _, _ = request(p, "PUT", "/api/settings", {"gain": 1, "ping_enabled": False},
                                   {"Content-Type": "application/json", "Origin": EVIL})
                self.assertEqual(st, 403)
                st, _, body = request(p, "PUT", "/api/settings", {"gain": 1, "ping_enabled": False},
                                      {"Content-Type": "application/json", "Host": "evil.example:%d" % p,
                                       "Origin": "http://evil.example:%d" % p})
                self.assertEqual(st, 403, body)
                self.assertIn("Host", body)
                # Reading through a rebound name is refused too (the state would leak otherwise).
                st, _, _ = request(p, "GET", "/api/state", headers={"Host": "evil.example:%d" % p})
                self.assertEqual(st, 403)
                # A WebSocket through the rebound name, with its "same-origin" Origin.
                ws = Ws(p, headers={"Host": "evil.example:%d" % p, "Origin": "http://evil.example:%d" % p})
                self.assertEqual(ws.status, 403)
                ws.s.close()

                # A simple request: text/plain needs no preflight in a browser; refused unread.
                st, _, _ = request(p, "PUT", "/api/settings", b'{"gain": 1}', {"Content-Type": "text/plain"})
                self.assertEqual(st, 415)
                st, _, _ = request(p, "PUT", "/api/settings", b'{"gain": 1}',
                                   {"Content-Type": "application/x-www-form-urlencoded", "Origin": own})
                self.assertEqual(st, 415)

                # Preflights: a foreign page's refused (no CORS headers); an allow-listed one answered.
                st, hd, _ = request(p, "OPTIONS", "/api/settings",
                                    headers={"Origin": EVIL, "Access-Control-Request-Method": "PUT"})
                self.assertEqual(st, 403)
                self.assertNotIn("Access-Control-Allow-Origin", hd)
                st, hd, _ = request(p, "OPTIONS", "/api/settings",
                                    headers={"Origin": "https://ecdis.example:8443", "Access-Control-Request-Method": "PUT"})
                self.assertEqual(st, 204)
                self.assertEqual(hd.get("Access-Control-Allow-Origin"), "https://ecdis.example:8443")
                # The allow-listed origin may read, but control needs the token (none configured: refused).
                st, hd, _ = request(p, "GET", "/api/state", headers={"Origin": "https://ecdis.example:8443"})
                self.assertEqual(st, 200)
                self.assertEqual(hd.get("Access-Control-Allow-Origin"), "https://ecdis.example:8443")
                st, _, _ = request(p, "PUT", "/api/settings", {"gain": 1},
                                   {"Content-Type": "application/json", "Origin": "https://ecdis.example:8443"})
                self.assertEqual(st, 403)
                ws = Ws(p, headers={"Origin": "https://ecdis.example:8443"})
                self.assertEqual(ws.status, 101)
                self.assertFalse(ws.recv_json("hello")["control"])
                ws.send_json({"type": "set", "id": 1, "settings": {"gain": 1}})
                self.assertFalse(ws.recv_json("result")["ok"])
                ws.s.close()

                # Nothing of it changed a setting.
                self.assertEqual(settings(d), before)
                m = d.metrics()
                self.assertGreaterEqual(m["echotwin_http_origin_refused_total"], 3)
                self.assertGreaterEqual(m["echotwin_http_host_refused_total"], 3)
                self.assertGreaterEqual(m["echotwin_http_content_type_refused_total"], 2)
                self.assertEqual(m["echotwin_http_preflights_total"], 1)

                # The console's own origin and a client without a browser (no Origin) still control.
                st, _, _ = request(p, "PUT", "/api/settings", {"gain": 3},
                                   {"Content-Type": "application/json; charset=utf-8", "Origin": own})
                self.assertEqual(st, 200)
                st, _, _ = request(p, "PUT", "/api/settings", {"gain": 4}, {"Content-Type": "application/json"})
                self.assertEqual(st, 200)
                self.assertEqual(settings(d)["gain"], 4)
                self.assertEqual(d.state()["control_access"], "open")

    def test_cross_site_text_plain_post_to_playback_is_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            rec = os.path.join(tmp, "run.rec")
            write_recording(rec)
            with h.Daemon("--play", rec, "--play-speed", "1", "--play-paused") as d:
                p = d.http_port
                self.assertTrue(json.loads(d.http_get("/api/playback"))["paused"])
                # What <form enctype="text/plain"> or fetch(..., {mode: "no-cors"}) sends from any page.
                st, _ = raw(p, "POST /api/playback HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nOrigin: %s\r\n"
                               "Content-Type: text/plain\r\nContent-Length: 17\r\nConnection: close\r\n\r\n"
                               '{"paused": false}' % (p, EVIL))
                self.assertIn(st, (403, 415))
                st, _ = raw(p, "POST /api/playback HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n"
                               "Content-Type: text/plain\r\nContent-Length: 17\r\nConnection: close\r\n\r\n"
                               '{"paused": false}' % p)
                self.assertEqual(st, 415)
                time.sleep(0.3)
                self.assertTrue(json.loads(d.http_get("/api/playback"))["paused"])
                # The console's own JSON POST is applied.
                st, _, body = request(p, "POST", "/api/playback", {"paused": False}, {"Content-Type": "application/json"})
                self.assertEqual(st, 200, body)
                self.assertFalse(json.loads(d.http_get("/api/playback"))["paused"])

    def test_another_loopback_address_without_a_token_is_view_only(self):
        port = h.free_port()
        try:
            socket.create_connection(("127.0.0.2", 9), timeout=0.2).close()
        except ConnectionRefusedError:
            pass  # reachable, nothing listening: fine
        except OSError as e:
            print("127.0.0.2 is not reachable here (%s); skipped" % e)
            sys.exit(77)
        d = h.Daemon("--http", "127.0.0.2:%d" % port)
        d.http_port = port
        # The harness polls 127.0.0.1; reach this one on its own address.
        d.http_get = lambda path: urllib.request.urlopen("http://127.0.0.2:%d%s" % (port, path), timeout=5).read().decode()
        with d:
            state = d.state()
            self.assertEqual(state["control_access"], "none")
            before = json.loads(d.http_get("/api/settings"))
            st, _, body = request(port, "PUT", "/api/settings", {"gain": 1, "ping_enabled": False},
                                  {"Content-Type": "application/json"}, host="127.0.0.2")
            self.assertEqual(st, 403, body)
            self.assertIn("view-only", body)
            ws = Ws(port, host="127.0.0.2", headers={"Origin": "http://127.0.0.2:%d" % port})
            self.assertEqual(ws.status, 101)
            hello = ws.recv_json("hello")
            self.assertFalse(hello["control"])
            self.assertEqual(hello["access"], "none")
            ws.send_json({"type": "set", "id": 1, "settings": {"ping_enabled": False}})
            self.assertFalse(ws.recv_json("result")["ok"])
            ws.send_json({"type": "auth", "id": 2, "token": "anything-at-all"})
            self.assertFalse(ws.recv_json("access")["ok"])
            ws.s.close()
            self.assertEqual(json.loads(d.http_get("/api/settings")), before)
            time.sleep(0.2)
            self.assertIn(b"view-only", bytes(d.log))


if __name__ == "__main__":
    unittest.main()
