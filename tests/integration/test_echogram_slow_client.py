"""Issue 7 reliability: one echogram client (TCP, Ping protocol) that never reads, beside 50 that
read normally. The 50 get every ping (consecutive ping numbers, good checksums, no stray bytes, read
by the independent decoder in ping_protocol.py); the silent one loses its oldest frames and is
disconnected (docs/operations.md "Fan-out and slow clients", counted in /metrics); the daemon's
resident memory stays bounded while it happens.

To make it quick the daemon runs with small queue limits from its configuration
(limits.echogram_queue_frames 4, echogram_drop_limit 20), pings every 100 ms (ping_interval_ms set
through /api/settings) with 5000 samples per ping (the embedded scene with device.samples_per_ping
raised: about 15 kB of frames per ping), and the silent client asks for a 4 KiB receive buffer.
Even so the kernel's send buffer on loopback takes a few MB of the silent client's backlog before
the daemon's own queue fills, about 20 s here; a reader would have to stall that long to be
dropped, so a loaded machine does not make the readers look slow.
"""

import json
import os
import selectors
import socket
import sys
import tempfile
import time
import unittest
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402

READERS = 50
QUEUE_FRAMES = 4
DROP_LIMIT = 20
PINGS_AFTER_DROP = 30
SAMPLES_PER_PING = 5000


def vmrss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def connect(port, rcvbuf):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)  # before connect: sets the window
    s.settimeout(5)
    s.connect(("127.0.0.1", port))
    return s


def put_settings(d, patch):
    req = urllib.request.Request("http://127.0.0.1:%d/api/settings" % d.http_port, data=json.dumps(patch).encode(),
                                 method="PUT", headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=5) as r:
        return json.loads(r.read())


class SlowEchogramClient(unittest.TestCase):
    def test_silent_client_is_dropped_and_the_others_get_every_ping(self):
        lat, lon = h.to_geo(2000, -2500)
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "daemon.json")
            with open(cfg, "w") as f:
                json.dump({"schema": "echotwin.daemon/1",
                           "limits": {"max_connections_per_address": READERS + 10,
                                      "echogram_queue_frames": QUEUE_FRAMES, "echogram_drop_limit": DROP_LIMIT}}, f)
            with open(os.path.join(h.TESTS, "..", "scenes", "default.json")) as f:
                scene = json.load(f)
            scene["device"]["samples_per_ping"] = SAMPLES_PER_PING
            scene_path = os.path.join(tmp, "scene.json")
            with open(scene_path, "w") as f:
                json.dump(scene, f)
            with h.Daemon("--config", cfg, scene=scene_path) as d:
                d.send(h.gga(lat, lon))
                s = put_settings(d, {"ping_interval_ms": 100})
                self.assertEqual(s["ping_interval_effective_ms"], 100)
                silent = connect(d.echo_port, 4096)
                d.clients.append(silent)
                readers = []
                sel = selectors.DefaultSelector()
                for _ in range(READERS):
                    sock = connect(d.echo_port, 1 << 20)
                    d.clients.append(sock)
                    sock.setblocking(False)
                    r = pp.Reader(sock)
                    r.numbers = []
                    r.closed = False
                    readers.append(r)
                    sel.register(sock, selectors.EVENT_READ, r)
                deadline = time.time() + 20  # the daemon accepts them from its backlog
                while d.metrics()['echotwin_clients{kind="echogram"}'] < READERS + 1:
                    self.assertLess(time.time(), deadline, "not all %d clients accepted" % (READERS + 1))
                    time.sleep(0.1)
                pid = d.proc.pid
                rss_start = None
                rss_max = 0
                dropped_at_ping = None
                depth_max_seen = 0
                deadline = time.time() + 150
                next_poll = 0.0
                while True:
                    self.assertLess(time.time(), deadline, "silent client not dropped in time; metrics %s" % d.metrics())
                    for key, _ in sel.select(timeout=0.2):
                        r = key.data
                        try:
                            data = r.sock.recv(1 << 16)
                        except BlockingIOError:
                            continue
                        if not data:
                            r.closed = True
                            sel.unregister(r.sock)
                            continue
                        r.buf += data
                        while True:
                            try:
                                msg_id, _, _, payload = r.next(timeout=0)
                            except TimeoutError:
                                break
                            if msg_id == pp.PROFILE:
                                p = pp.profile(payload)
                                self.assertEqual(len(p["samples"]), SAMPLES_PER_PING, d.state()["fidelity"])
                                r.numbers.append(p["ping_number"])
                    if time.time() >= next_poll:
                        next_poll = time.time() + 0.5
                        rss = vmrss_kb(pid)
                        rss_max = max(rss_max, rss)
                        if rss_start is None and min(len(r.numbers) for r in readers) >= 5:
                            rss_start = rss
                        m = d.metrics()
                        depth_max_seen = max(depth_max_seen, m["echotwin_echogram_queue_depth_max"])
                        if dropped_at_ping is None and m["echotwin_echogram_clients_dropped_total"] >= 1:
                            dropped_at_ping = max(r.numbers[-1] for r in readers if r.numbers)
                    if dropped_at_ping is not None and all(
                            r.numbers and r.numbers[-1] >= dropped_at_ping + PINGS_AFTER_DROP for r in readers):
                        break
                m = d.metrics()
                # Exactly the silent client was dropped, after losing frames from its own queue.
                self.assertEqual(m["echotwin_echogram_clients_dropped_total"], 1, m)
                self.assertEqual(m['echotwin_clients{kind="echogram"}'], READERS, m)
                self.assertGreater(m["echotwin_echogram_frames_dropped_total"], DROP_LIMIT, m)
                # No queue ever held more than its limit (sampled twice a second while it filled).
                self.assertGreaterEqual(depth_max_seen, QUEUE_FRAMES)
                self.assertLessEqual(depth_max_seen, QUEUE_FRAMES)
                # The daemon closed it: what was in flight can still be read, then the end of stream.
                silent.settimeout(10)
                with self.assertRaises((ConnectionError, EOFError)):
                    while True:
                        if not silent.recv(1 << 16):
                            raise EOFError
                # The readers got every ping, in order, intact, and are still connected.
                for i, r in enumerate(readers):
                    self.assertFalse(r.closed, "reader %d was disconnected" % i)
                    self.assertEqual(r.bad_checksums, 0)
                    self.assertEqual(r.skipped, 0)
                    n = r.numbers
                    self.assertEqual(n, list(range(n[0], n[0] + len(n))), "reader %d missed pings" % i)
                    self.assertGreater(len(n), PINGS_AFTER_DROP)
                # Bounded memory: the daemon holds at most QUEUE_FRAMES pings of 15 kB per client;
                # 8 MiB of slack for the allocator and 51 sessions' buffers.
                self.assertIsNotNone(rss_start)
                self.assertLess(rss_max - rss_start, 8192, "VmRSS grew from %d to %d kB" % (rss_start, rss_max))
                self.assertTrue(d.alive())


if __name__ == "__main__":
    unittest.main()
