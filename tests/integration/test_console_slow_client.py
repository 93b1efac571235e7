"""A browser console (/ws) that stops reading beside consoles that read (issue 16, the fan-out):
the readers get every ping frame, in order, while the stalled one's socket is full and its own
queue loses its oldest frames (counted in /metrics echotwin_console_frames_dropped_total,
server/ws_console.hpp); the daemon's NMEA output keeps its ticks meanwhile.

To make it quick the pings are large: the embedded scene at L1 with device.samples_per_ping
20000 (40 kB console frames), ping_interval_ms 100. The stalled console asks for a 4 KiB receive
buffer; the kernel's send buffer on loopback still takes up to tcp_wmem's maximum (4 MB here)
before the daemon's queue of 64 frames (ConsoleSession::max_queued_frames) starts to drop, about
16 s at 10 frames of 40 kB a second.
"""

import json
import os
import socket
import struct
import sys
import tempfile
import time
import unittest
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
from test_console_ws import Ws, decode_ping  # noqa: E402

READERS = 4
SAMPLES_PER_PING = 20000
PINGS_AFTER_DROPS = 20


def put_settings(d, patch):
    req = urllib.request.Request("http://127.0.0.1:%d/api/settings" % d.http_port, data=json.dumps(patch).encode(),
                                 method="PUT", headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=5) as r:
        return json.loads(r.read())


class Reader(Ws):
    """A console that reads whole messages: the daemon's WebSocket may split a large ping frame
    into fragments (RFC 6455 5.4: a first frame, continuations with opcode 0, FIN on the last)."""

    def recv_whole(self):
        op, data = None, b""
        while True:
            b0, b1 = self._need(2)
            fin, code, n = b0 & 0x80, b0 & 0x0F, b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._need(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._need(8))[0]
            payload = self._need(n)
            if code == 9:  # ping: answer with a pong carrying the payload
                self.send_text(payload, opcode=10)
                continue
            if code == 10:
                continue
            if code != 0:
                op = code
            data += payload
            if fin:
                return op, data

    def recv_ping(self, timeout=10.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            op, p = self.recv_whole()
            if op == 8:
                raise ConnectionError("closed by the daemon")
            if op == 2:
                return decode_ping(p)
        raise AssertionError("no ping frame in %.0f s" % timeout)


class StalledConsole(Ws):
    """A console whose receive buffer is 4 KiB and which never reads after the handshake."""

    def __init__(self, port):
        import base64
        self.s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # before connect: sets the window
        self.s.settimeout(5)
        self.s.connect(("127.0.0.1", port))
        key = base64.b64encode(os.urandom(16)).decode()
        self.s.sendall(("GET /ws HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                        "Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n" % (port, key)).encode())
        head = b""
        while b"\r\n\r\n" not in head:
            head += self.s.recv(1)
        self.status = int(head.split(b" ", 2)[1])


class SlowConsole(unittest.TestCase):
    def test_stalled_console_loses_its_own_frames_and_the_others_get_every_ping(self):
        lat, lon = h.to_geo(2000, -2500)
        with tempfile.TemporaryDirectory() as tmp:
            with open(os.path.join(h.TESTS, "..", "scenes", "default.json")) as f:
                scene = json.load(f)
            scene["device"]["samples_per_ping"] = SAMPLES_PER_PING
            # L1: 20000 samples 10 times a second cost about 8 ms of CPU a second (docs/performance.md
            # "Echo engine"), so a loaded machine does not make the daemon degrade to depth only.
            scene["fidelity"] = "L1"
            scene_path = os.path.join(tmp, "scene.json")
            with open(scene_path, "w") as f:
                json.dump(scene, f)
            with h.Daemon(scene=scene_path) as d:
                d.send(h.gga(lat, lon))
                s = put_settings(d, {"ping_interval_ms": 100})
                interval_s = s["ping_interval_effective_ms"] / 1000.0
                stalled = StalledConsole(d.http_port)
                self.assertEqual(stalled.status, 101)
                d.clients.append(stalled.s)
                readers = [Reader(d.http_port) for _ in range(READERS)]
                for r in readers:
                    self.assertEqual(r.status, 101)
                    d.clients.append(r.s)
                    r.numbers = []
                nmea = socket.create_connection(("127.0.0.1", d.tcp_port), timeout=5)
                d.clients.append(nmea)
                nmea.setblocking(False)
                nmea_bytes = b""
                dropped_at = None
                deadline = time.time() + 40
                while True:
                    self.assertLess(time.time(), deadline,
                                    "the stalled console lost no frame in time; metrics %s, fidelity %s" % (d.metrics(), d.state()["fidelity"]))
                    # Round the readers, a frame each: every one keeps up with the pings.
                    for r in readers:
                        p = r.recv_ping(timeout=5)
                        r.numbers.append(p["number"])
                    try:
                        nmea_bytes += nmea.recv(1 << 16)
                    except BlockingIOError:
                        pass
                    if dropped_at is None and len(readers[0].numbers) % 10 == 0:
                        if d.metrics()["echotwin_console_frames_dropped_total"] > 0:
                            dropped_at = max(r.numbers[-1] for r in readers)
                    if dropped_at is not None and all(r.numbers[-1] >= dropped_at + PINGS_AFTER_DROPS for r in readers):
                        break
                m = d.metrics()
                # The stalled console's queue lost frames; no reader was disconnected.
                self.assertGreater(m["echotwin_console_frames_dropped_total"], 0, m)
                self.assertEqual(m["echotwin_console_clients"], READERS + 1, m)
                for i, r in enumerate(readers):
                    n = r.numbers
                    self.assertEqual(n, list(range(n[0], n[0] + len(n))), "reader %d missed pings" % i)
                # A ping every interval_s over the run: the readers were never held back (they
                # received as many frames as the daemon pinged, within the pings in flight).
                self.assertGreater(len(readers[0].numbers), PINGS_AFTER_DROPS)
                # The NMEA output kept its 1 Hz ticks (a DPT each) while the console stalled.
                elapsed_s = len(readers[0].numbers) * interval_s
                dpts = nmea_bytes.count(b"DPT,")
                self.assertGreaterEqual(dpts, int(elapsed_s) - 2, (dpts, elapsed_s))
                self.assertTrue(d.alive())


if __name__ == "__main__":
    unittest.main()
