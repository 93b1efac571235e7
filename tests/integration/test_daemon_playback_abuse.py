"""echotwind --play under abuse (review of the playback feature): what broke, kept broken no more.

- Consoles that stop reading while a recording plays as fast as possible and its controls are
  used in a loop: each control sends every console two text messages, and a console whose queue
  is full is dropped from inside the loop over the consoles. That loop erased from the set it
  iterated (the daemon died of SIGSEGV after a few hundred requests); the daemon must stay up
  and drop the silent consoles.
- Pause keeps the virtual clock where it was paused; it used to snap back to the last event, so
  at a slow speed every pause / resume lost the time since that event (the bar jumped back).
- A paced playback faster than the CPU can run it (many ships at 10000 x) ran every due event
  in one go on the io thread: the API, the consoles and SIGTERM waited ever longer. It runs in
  slices now; the API must answer while it catches up.
- A ship whose nmea_in is IPv6 (udp://[::1]:P) gets the datagrams recorded on it (dst= names it
  in brackets) and the other ships do not.
"""

import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
import test_console_ws as tw  # noqa: E402
import test_daemon_playback as tp  # noqa: E402


def small_buffer_ws(port):
    """A console WebSocket whose receive buffer is tiny, so that a daemon writing to it that never
    gets read fills it at once."""
    orig = socket.create_connection

    def conn(addr, timeout=None, *args):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 2048)
        s.settimeout(timeout)
        s.connect(addr)
        return s

    socket.create_connection = conn
    try:
        return tw.Ws(port)
    finally:
        socket.create_connection = orig


def gga_recording(path, spans, step_s=0.5):
    """One GGA + HDT datagram every step_s over each (t0, t1, dst, north) span."""
    lines = ["#echotwin.record/1 listen=test"]
    for t0, t1, dst, north in spans:
        n = int((t1 - t0) / step_s) + 1
        for i in range(n):
            t = t0 + step_s * i
            lat, lon = h.to_geo(1500.0 + i, north)
            lines.append("#@ t=%.6f src=udp://127.0.0.1:40000%s lines=2" % (t, " dst=" + dst if dst else ""))
            lines += [h.gga(lat, lon, tp.hhmmss(t)).rstrip("\r\n"), h.hdt(90.0).rstrip("\r\n")]
    with open(path, "w", encoding="ascii") as f:
        f.write("\n".join(lines) + "\n")


class PlaybackAbuse(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_silent_consoles_while_controls_loop_over_an_asap_playback(self):
        rec = os.path.join(self.tmp.name, "long.rec")
        gga_recording(rec, [(tp.T0, tp.T0 + 300.0, None, 1800.0)])
        with h.Daemon("--play", rec, "--play-speed", "asap", "--play-paused", "--seed", "7") as d:
            consoles = [small_buffer_ws(d.http_port) for _ in range(3)]
            time.sleep(0.3)
            tp.post(d, "/api/playback", {"paused": False})
            # A silent console is dropped when 256 text messages wait in its queue (each control
            # sends two, once the kernel's buffers are full of ping frames), or at its first message
            # after a write has stalled for 30 s (server/ws_console.hpp max_queued_text,
            # max_write_stall_s). A loaded machine serves few requests a second, and then the stall
            # is what drops them: so the loop runs until all three are dropped, for at most twice
            # the stall limit (the buffers fill first).
            max_write_stall_s = 30.0
            deadline = time.time() + 2 * max_write_stall_s
            posts = 0
            next_look = 0.0
            while time.time() < deadline and d.alive():
                try:
                    tp.post(d, "/api/playback", {"seek_by_s": -100})
                except OSError:
                    break
                posts += 1
                if time.time() >= next_look:
                    next_look = time.time() + 0.5
                    if d.metrics()["echotwin_console_clients_dropped_total"] >= 3:
                        break
            self.assertTrue(d.alive(), "echotwind died after %d requests: %s" % (posts, d.log.decode(errors="replace")[-2000:]))
            m = d.metrics()
            self.assertEqual(m["echotwin_console_clients_dropped_total"], 3.0, "after %d requests" % posts)
            self.assertEqual(m["echotwin_console_clients"], 0.0)
            for c in consoles:
                c.close()

    def test_pause_keeps_the_clock_where_it_was_paused(self):
        rec = os.path.join(self.tmp.name, "short.rec")
        gga_recording(rec, [(tp.T0, tp.T0 + 20.0, None, 1800.0)])
        with h.Daemon("--play", rec, "--play-speed", "0.1") as d:
            for _ in range(3):
                time.sleep(0.7)
                before = tp.playback(d)["position_s"]
                paused = tp.post(d, "/api/playback", {"paused": True})["position_s"]
                self.assertGreaterEqual(paused, before)
                time.sleep(0.3)
                self.assertEqual(tp.playback(d)["position_s"], paused)
                resumed = tp.post(d, "/api/playback", {"paused": False})["position_s"]
                self.assertGreaterEqual(resumed, paused)
            # Three cycles of 0.7 s at 0.1 x: about 0.21 s of recording, not 0 (each pause used to
            # go back to the last event, here the first datagram).
            self.assertGreater(tp.playback(d)["position_s"], tp.T0 + 0.15)

    def test_a_paced_playback_the_cpu_cannot_keep_up_with_leaves_the_api_answering(self):
        rec = os.path.join(self.tmp.name, "gap.rec")
        gga_recording(rec, [(tp.T0, tp.T0 + 1.0, None, 1800.0), (tp.T0 + 20000.0, tp.T0 + 20001.0, None, 1800.0)])
        cfg = os.path.join(self.tmp.name, "fleet.json")
        with open(cfg, "w", encoding="ascii") as f:
            json.dump({"schema": "echotwin.daemon/1", "ships": [{"id": "S%d" % i} for i in range(16)]}, f)
        d = h.Daemon("--config", cfg, "--play", rec, "--play-speed", "10000", "--play-paused")
        with d:
            tp.post(d, "/api/playback", {"paused": False})
            t0 = time.time()
            worst = 0.0
            while time.time() - t0 < 4.0:
                a = time.time()
                st = tp.playback(d)  # a 5 s timeout: a held io thread fails here
                worst = max(worst, time.time() - a)
                if st["ended"]:
                    break
                time.sleep(0.1)
            self.assertLess(worst, 1.0)
            a = time.time()
            d.proc.send_signal(signal.SIGTERM)
            self.assertEqual(d.proc.wait(10), 0)
            self.assertLess(time.time() - a, 5.0)

    def test_an_ipv6_input_gets_the_datagrams_recorded_on_it(self):
        rec = os.path.join(self.tmp.name, "two.rec")
        gga_recording(rec, [(tp.T0, tp.T0 + 10.0, "udp://127.0.0.1:21001", 1800.0),
                            (tp.T0, tp.T0 + 10.0, "udp://[::1]:21002", 2300.0)])
        port = h.free_port()
        cfg = os.path.join(self.tmp.name, "v6.json")
        with open(cfg, "w", encoding="ascii") as f:
            json.dump({"schema": "echotwin.daemon/1", "http": ["127.0.0.1:%d" % port],
                       "ships": [{"id": "A", "nmea_in": ["udp://127.0.0.1:21001"], "nmea_out": ["tcp://127.0.0.1:0"],
                                  "echogram_out": ["tcp://127.0.0.1:0"]},
                                 {"id": "B", "nmea_in": ["udp://[::1]:21002"]}]}, f)
        p = subprocess.Popen([os.path.join(h.BIN, "echotwind"), "--config", cfg, "--play", rec, "--play-speed", "asap",
                              "--log-level", "warn"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            def metrics(ship):
                with urllib.request.urlopen("http://127.0.0.1:%d/metrics?ship=%s" % (port, ship), timeout=5) as r:
                    return {l.rsplit(" ", 1)[0]: float(l.rsplit(" ", 1)[1]) for l in r.read().decode().splitlines()
                            if l and not l.startswith("#")}

            deadline = time.time() + 20
            while True:
                try:
                    with urllib.request.urlopen("http://127.0.0.1:%d/api/playback" % port, timeout=5) as r:
                        if json.loads(r.read())["ended"]:
                            break
                except OSError:
                    pass
                self.assertLess(time.time(), deadline, "the playback did not end")
                time.sleep(0.1)
            self.assertEqual(metrics("A")["echotwin_input_datagrams_total"], 21.0)
            self.assertEqual(metrics("B")["echotwin_input_datagrams_total"], 21.0)
        finally:
            p.send_signal(signal.SIGTERM)
            p.wait(10)


if __name__ == "__main__":
    unittest.main()
