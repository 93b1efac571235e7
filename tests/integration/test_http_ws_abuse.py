"""Issue 7 reliability: hostile HTTP and WebSocket clients on the daemon's one HTTP port.

test_console_ws.py checks one request of each kind of refusal. This one goes further: 1000
malformed, oversized or impolite HTTP requests over real sockets, each answered with its error
status (or, for a request cut off, just closed), with /api/state served in between and the settings
unchanged at the end and no connection slot left taken; WebSocket clients that break RFC 6455 (unmasked frames, a reserved opcode,
invalid UTF-8, an oversized fragmented message, an oversized control frame, a 2^63-byte length) are
closed with the RFC's status code while a well-behaved console on the same daemon keeps working;
binary and malformed messages get an error answer and the console stays open. Memory stays flat.
"""

import json
import os
import socket
import struct
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
from test_console_ws import Ws  # noqa: E402

REQUESTS = 1000


def vmrss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def exchange(port, data, timeout=10.0):
    """Sends raw bytes, half-closes, reads until the daemon closes; returns (status or None, answer)."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        try:
            s.sendall(data)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the daemon answered and closed before taking everything (an oversized request)
        try:
            s.shutdown(socket.SHUT_WR)
        except OSError:
            pass  # already closed by the daemon; its answer may still be readable
        out = b""
        try:
            while True:
                chunk = s.recv(65536)
                if not chunk:
                    break
                out += chunk
        except ConnectionResetError:
            pass
    if not out.startswith(b"HTTP/1."):
        return None, out
    return int(out.split(b" ", 2)[1]), out


def upgrade(path="/ws", extra=""):
    return ("GET %s HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n%s\r\n" % (path, extra)).encode()


# (what, request bytes, the statuses it may get). A request cut off by its client is answered 400
# too: the test half-closes its side after sending.
BAD_REQUESTS = [
    ("binary garbage", b"\x00\x01\x02garbage\r\n\r\n", {400}),
    ("no request line", b"\r\n\r\n\r\n", {400}),
    ("header over 8 KiB", b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Big: " + b"a" * 9000 + b"\r\n\r\n", {431}),
    ("target over 8 KiB", b"GET /" + b"a" * 9000 + b" HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", {431}),
    ("body over 64 KiB announced", b"PUT /api/settings HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 1000000\r\n\r\n", {413}),
    ("bad chunk size", b"PUT /api/settings HTTP/1.1\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\n{}\r\n0\r\n\r\n", {400}),
    ("bad content length", b"PUT /api/settings HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: -5\r\n\r\n", {400}),
    ("HTTP/9.9", b"GET /api/state HTTP/9.9\r\nHost: 127.0.0.1\r\n\r\n", {400}),
    ("unknown method", b"BREW /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", {405}),
    ("path traversal", b"GET /../../../etc/passwd HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", {404}),
    ("bad query escape", b"GET /api/logbook?from=%zz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n", {400}),
    ("settings not JSON", b"PUT /api/settings HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: 9\r\nConnection: close\r\n\r\n{\"gain\":7", {400}),
    ("settings bad value", b"PUT /api/settings HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: 12\r\nConnection: close\r\n\r\n{\"gain\":99}\n", {400}),
    ("upgrade without key", upgrade(extra="Sec-WebSocket-Version: 13\r\n"), {400}),
    ("upgrade, version 8", upgrade(extra="Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 8\r\n"), {426}),
    ("cut off in the headers", b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Half: ", {400}),
]


def ws_frame(opcode, payload, fin=True, mask=True, length=None):
    n = len(payload) if length is None else length
    b0 = (0x80 if fin else 0) | opcode
    if n < 126:
        hdr = struct.pack("!BB", b0, (0x80 if mask else 0) | n)
    elif n < 65536:
        hdr = struct.pack("!BBH", b0, (0x80 if mask else 0) | 126, n)
    else:
        hdr = struct.pack("!BBQ", b0, (0x80 if mask else 0) | 127, n)
    if not mask:
        return hdr + payload
    key = os.urandom(4)
    return hdr + key + bytes(c ^ key[i % 4] for i, c in enumerate(payload))


def raw_frame(ws):
    """The next frame as sent, pongs included (Ws.recv skips them)."""
    b0, b1 = ws._need(2)
    n = b1 & 0x7F
    if n == 126:
        n = struct.unpack("!H", ws._need(2))[0]
    elif n == 127:
        n = struct.unpack("!Q", ws._need(8))[0]
    return b0 & 0x0F, ws._need(n)


def close_code(ws, timeout=10.0):
    """Reads until the daemon closes the console: the close frame's status code, or None for a bare close."""
    ws.s.settimeout(timeout)
    try:
        while True:
            op, payload = ws.recv()
            if op == 8:
                return struct.unpack("!H", payload[:2])[0] if len(payload) >= 2 else None
    except (ConnectionError, OSError):
        return None


class Abuse(unittest.TestCase):
    def test_thousand_bad_http_requests_and_the_daemon_keeps_serving(self):
        with h.Daemon() as d:
            settings_before = json.loads(d.http_get("/api/settings"))
            pid = d.proc.pid
            rss_warm = None
            counts = {}
            for i in range(REQUESTS):
                what, data, allowed = BAD_REQUESTS[i % len(BAD_REQUESTS)]
                status, answer = exchange(d.http_port, data)
                self.assertIn(status, allowed, "%s: %r" % (what, answer[:200]))
                if status is not None:
                    # An error answer says why, in its body.
                    self.assertGreater(len(answer.split(b"\r\n\r\n", 1)[1]), 0, what)
                    self.assertNotIn(b"root:", answer)
                counts[status] = counts.get(status, 0) + 1
                if i % 100 == 99:
                    s = d.state()  # served between the bad ones
                    self.assertIn("input", s)
                if i == 199:
                    rss_warm = vmrss_kb(pid)
            self.assertTrue(d.alive())
            self.assertGreaterEqual(counts.get(400, 0), REQUESTS // 4, counts)
            self.assertGreater(counts.get(431, 0), 0, counts)
            self.assertGreater(counts.get(413, 0), 0, counts)
            # Nothing of it changed a setting.
            self.assertEqual(json.loads(d.http_get("/api/settings")), settings_before)
            # Flat: no per-request allocation that stays (2 MiB of allocator slack).
            rss_end = vmrss_kb(pid)
            self.assertLess(rss_end - rss_warm, 2048, "VmRSS grew from %d to %d kB" % (rss_warm, rss_end))
            # No connection slot leaked: the per-address limit (64) would refuse these otherwise.
            socks = [socket.create_connection(("127.0.0.1", d.http_port), timeout=5) for _ in range(60)]
            try:
                self.assertIn("input", d.state())
            finally:
                for s in socks:
                    s.close()
            m = d.metrics()
            self.assertGreater(m["echotwin_http_requests_total"], 0)

    def test_websocket_protocol_violations_close_only_that_console(self):
        with h.Daemon() as d:
            good = Ws(d.http_port)
            self.assertEqual(good.status, 101)
            good.recv_json("hello")

            def still_good():
                good.send_json({"type": "ping", "id": 42})
                self.assertEqual(good.recv_json("pong")["id"], 42)

            # Messages that are wrong but legal WebSocket: an error answer, the console stays.
            w = Ws(d.http_port)
            w.recv_json("hello")
            w.s.sendall(ws_frame(2, b"\x00\x01binary from a client"))
            self.assertIn("binary", w.recv_json("error")["error"])
            for _ in range(200):
                w.send_text("{not json")
            for _ in range(200):
                self.assertTrue(w.recv_json("error")["error"])
            w.s.sendall(ws_frame(9, b"are you there"))  # a client ping gets a pong with its payload
            deadline = time.time() + 10
            while True:
                op, payload = raw_frame(w)
                if op == 10:
                    self.assertEqual(payload, b"are you there")
                    break
                self.assertLess(time.time(), deadline, "no pong")
            w.send_json({"type": "ping", "id": 1})
            self.assertEqual(w.recv_json("pong")["id"], 1)
            w.close()

            # RFC 6455 violations: the daemon closes with the RFC's code (section 7.4.1).
            violations = [
                ("unmasked client frame", ws_frame(1, b'{"type":"ping"}', mask=False), {1002}),
                ("reserved opcode 3", ws_frame(3, b"x"), {1002}),
                ("invalid UTF-8 text", ws_frame(1, b'{"type":"\xff\xfe"}'), {1007}),
                ("fragmented message over 16 KiB",
                 ws_frame(1, b"x" * 9000, fin=False) + ws_frame(0, b"x" * 9000, fin=False) + ws_frame(0, b"x", fin=True),
                 {1009}),
                ("control frame over 125 bytes", ws_frame(9, b"p" * 200), {1002}),
                ("continuation without a start", ws_frame(0, b"x"), {1002}),
                ("length 2^63", ws_frame(2, b"", length=1 << 63)[:10], {1002, 1009}),
            ]
            for what, data, codes in violations:
                v = Ws(d.http_port)
                v.recv_json("hello")
                v.s.sendall(data)
                code = close_code(v)
                v.close()
                self.assertIn(code, codes, what)
                still_good()
            self.assertTrue(d.alive())
            m = d.metrics()
            self.assertGreaterEqual(m["echotwin_console_messages_rejected_total"], 201, m)
            self.assertGreaterEqual(m["echotwin_console_clients_total"], 2 + len(violations), m)
            # A console that comes now is served as usual.
            late = Ws(d.http_port)
            self.assertTrue(late.recv_json("hello")["control"])
            late.close()
            still_good()
            good.close()


if __name__ == "__main__":
    unittest.main()
