"""A TCP NMEA client that never reads, beside several that read normally (docs/operations.md
"Fan-out and slow clients"). The readers get every output tick, in order; the silent one loses
the oldest ticks from its own queue and is disconnected exactly after limits.nmea_drop_limit
discards in a row (counted in /metrics); no queue holds more than limits.nmea_queue_buffers; the
daemon's memory stays bounded and /api/state keeps answering.

To make it quick the daemon sends its NMEA every 100 ms (nmea.interval_s) with an HBT in every
tick (nmea.hbt_interval_s 0.1; its sequence digit, 0-9, numbers the ticks), and each NMEA session's
send buffer is fixed small (limits.nmea_send_buffer_bytes), so the kernel takes only a few kB of
the silent client's backlog before the daemon's own queue fills (about 12 kB here: ~9 s of ticks;
with the kernel's autotuning it takes megabytes and the drop would not come within the test). The
silent client also asks for a 4 KiB receive buffer before it connects (that sets the window it
offers).

The HBT digit shows a gap of any length but a multiple of ten; the exact discard count shows the
rest: every discard is counted, and all DROP_LIMIT + 1 of them are the silent client's. A tick is
about 125 bytes, so an unbounded queue would add only a few kB of VmRSS here: the queue-depth
gauge is the tight check of the bound, VmRSS the loose one.
"""

import json
import os
import re
import selectors
import socket
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

READERS = 8
QUEUE_BUFFERS = 8
DROP_LIMIT = 40
SEND_BUFFER_BYTES = 4096
INTERVAL_S = 0.1
TICKS_AFTER_DROP = 30  # the readers must go on this long after the silent client is gone

HBT = re.compile(r"^\$SDHBT,[0-9.]*,[AV],([0-9])\*[0-9A-F]{2}$")


def vmrss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def connect(port, rcvbuf=None):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)  # before connect: sets the window
    s.settimeout(5)
    s.connect(("127.0.0.1", port))
    return s


class Reader:
    """One reading client: its lines, and the HBT sequence digit of each tick it got."""

    def __init__(self, sock):
        self.sock = sock
        self.buf = b""
        self.ticks = []       # HBT sequence digits, in arrival order
        self.bad_lines = []   # lines that are not whole, checksummed sentences
        self.closed = False

    def feed(self, data):
        self.buf += data
        *lines, self.buf = self.buf.split(b"\r\n")
        for raw in lines:
            line = raw.decode("ascii", errors="replace")
            if not h.checksum_ok(line):
                self.bad_lines.append(line)
                continue
            m = HBT.match(line)
            if m:
                self.ticks.append(int(m.group(1)))


class SlowNmeaClient(unittest.TestCase):
    def test_silent_client_is_dropped_and_the_readers_get_every_tick(self):
        lat, lon = h.to_geo(2000, -2500)
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "daemon.json")
            with open(cfg, "w") as f:
                json.dump({"schema": "echotwin.daemon/1",
                           "limits": {"nmea_queue_buffers": QUEUE_BUFFERS, "nmea_drop_limit": DROP_LIMIT,
                                      "nmea_send_buffer_bytes": SEND_BUFFER_BYTES},
                           "ships": [{"nmea": {"interval_s": INTERVAL_S, "hbt_interval_s": INTERVAL_S}}]}, f)
            with h.Daemon("--config", cfg) as d:
                d.send(h.gga(lat, lon))
                silent = connect(d.tcp_port, 4096)
                d.clients.append(silent)
                readers = []
                sel = selectors.DefaultSelector()
                for _ in range(READERS):
                    sock = connect(d.tcp_port)
                    d.clients.append(sock)
                    sock.setblocking(False)
                    r = Reader(sock)
                    readers.append(r)
                    sel.register(sock, selectors.EVENT_READ, r)
                deadline = time.time() + 10
                while d.metrics()['echotwin_clients{kind="nmea"}'] < READERS + 1:
                    self.assertLess(time.time(), deadline, "not all %d clients accepted" % (READERS + 1))
                    time.sleep(0.05)
                pid = d.proc.pid
                rss_start = vmrss_kb(pid)
                rss_max = rss_start
                depth_max_seen = 0
                dropped_at = None      # reader ticks when the drop was first seen
                started = time.time()
                deadline = started + 30
                next_poll = 0.0
                while True:
                    self.assertLess(time.time(), deadline, "silent client not dropped in time; metrics %s" % d.metrics())
                    for key, _ in sel.select(timeout=0.05):
                        r = key.data
                        try:
                            data = r.sock.recv(1 << 16)
                        except BlockingIOError:
                            continue
                        if not data:
                            r.closed = True
                            sel.unregister(r.sock)
                            continue
                        r.feed(data)
                    if time.time() >= next_poll:
                        next_poll = time.time() + 0.2
                        rss_max = max(rss_max, vmrss_kb(pid))
                        m = d.metrics()
                        depth_max_seen = max(depth_max_seen, m["echotwin_nmea_queue_depth_max"])
                        if dropped_at is None:
                            if m["echotwin_nmea_clients_dropped_total"] >= 1:
                                dropped_at = min(len(r.ticks) for r in readers)
                            else:
                                # Not dropped yet: it may have lost at most the limit.
                                self.assertLessEqual(m["echotwin_nmea_buffers_dropped_total"], DROP_LIMIT, m)
                        # The HTTP side answers while it happens.
                        self.assertIn("depth_below_transducer_m", json.dumps(d.state()))
                    if dropped_at is not None and all(len(r.ticks) >= dropped_at + TICKS_AFTER_DROP for r in readers):
                        break
                elapsed = time.time() - started
                m = d.metrics()
                # Exactly the silent client was dropped, after exactly DROP_LIMIT + 1 discards: one past
                # the limit. Every discard is counted, so a reader that lost a tick would show here too.
                self.assertEqual(m["echotwin_nmea_clients_dropped_total"], 1, m)
                self.assertEqual(m['echotwin_clients{kind="nmea"}'], READERS, m)
                self.assertEqual(m["echotwin_nmea_buffers_dropped_total"], DROP_LIMIT + 1, m)
                # Its queue filled to the limit and never past it (sampled five times a second).
                self.assertEqual(depth_max_seen, QUEUE_BUFFERS)
                # The daemon closed it: what the kernel still held can be read, then the end of stream.
                silent.settimeout(10)
                held = 0
                with self.assertRaises((ConnectionError, EOFError)):
                    while True:
                        data = silent.recv(1 << 16)
                        if not data:
                            raise EOFError
                        held += len(data)
                # The kernel held a few kB of it, not the megabytes of an autotuned buffer.
                self.assertLess(held, 64 * 1024)
                # The readers got every tick, in order, whole, and are still connected.
                for i, r in enumerate(readers):
                    self.assertFalse(r.closed, "reader %d was disconnected" % i)
                    self.assertEqual(r.bad_lines, [], "reader %d" % i)
                    gaps = [(k, a, b) for k, (a, b) in enumerate(zip(r.ticks, r.ticks[1:])) if b != (a + 1) % 10]
                    self.assertEqual(gaps, [], "reader %d missed ticks" % i)
                    self.assertGreater(len(r.ticks), DROP_LIMIT + TICKS_AFTER_DROP)
                # Bounded memory: the queues hold a few hundred bytes per tick.
                self.assertLess(rss_max - rss_start, 4096, "VmRSS grew from %d to %d kB" % (rss_start, rss_max))
                self.assertTrue(d.alive())
                print("silent client dropped; %.1f s, readers got %d..%d ticks, kernel held %d bytes of it, "
                      "VmRSS %d -> max %d kB" % (elapsed, min(len(r.ticks) for r in readers),
                                                 max(len(r.ticks) for r in readers), held, rss_start, rss_max),
                      file=sys.stderr)


if __name__ == "__main__":
    unittest.main()
