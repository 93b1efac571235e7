"""Issue 10 item 1: the daemon's own input from a record file (echotwind --play), at N x speed or
as fast as possible, with pause, speed and seek from the HTTP API.

What is checked, and why:
- The daemon playing a recording runs the very schedule `echotwin replay` runs (RecordPlayer), so
  what its NMEA TCP clients and echogram clients receive is the offline replay's output byte for
  byte, as fast as possible and at 10 x (paced: no faster than a tenth of the recording's span).
- Pause stops the virtual clock and the output; seek moves the state to the recording's at the
  new time (position against the track the file was written from) and pings resume from there,
  back or forth; a bad request (unknown key, bad speed, a time outside the recording, both seek
  forms, a non-object) is refused with the key and reason and changes nothing.
- A live daemon has no /api/playback (404); a malformed file names file and line and the daemon
  does not start; bad playback flags print usage.

The recording is written here from a straight track at 6 kn across the embedded world, received
at times of its own, so every expected position is known without the code under test.
"""

import json
import math
import os
import select
import socket
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402

ECHOTWIN = os.path.join(h.BIN, "echotwin")
SEED = "7"
T0 = 1797163200.0   # 2026-12-13 12:00:00 UTC
SPAN_S = 40.0
KN = 1852.0 / 3600.0
SPEED_KN = 6.0
START_EN = (1500.0, 1800.0)  # local east/north (m) of the embedded world, ~40 m deep


def track(t):
    """Position (lat, lon) of the recorded ship at time t: due east at SPEED_KN."""
    e = START_EN[0] + (t - T0) * SPEED_KN * KN
    return h.to_geo(e, START_EN[1])


def hhmmss(t):
    d = t % 86400.0
    return "%02d%02d%05.2f" % (int(d // 3600), int(d % 3600 // 60), d % 60)


def write_recording(path):
    """GGA + RMC + HDT every 0.5 s, each datagram received 20 ms after its sentence time."""
    lines = ["#echotwin.record/1 listen=udp://127.0.0.1:10110"]
    n = int(SPAN_S / 0.5) + 1
    for i in range(n):
        t = T0 + 0.5 * i
        lat, lon = track(t)
        gga = h.gga(lat, lon, hhmmss(t))
        rmc = h.sentence("GPRMC,%s,A,%s,%s,%.1f,90.0,131226,,,A" % (
            hhmmss(t), h.dm(lat, 2, "N", "S"), h.dm(lon, 3, "E", "W"), SPEED_KN))
        hdt = h.hdt(90.0)
        lines.append("#@ t=%.6f src=udp://127.0.0.1:40000 dst=udp://127.0.0.1:10110 lines=3" % (t + 0.02))
        lines += [s.rstrip("\r\n") for s in (gga, rmc, hdt)]
    with open(path, "w", encoding="ascii") as f:
        f.write("\n".join(lines) + "\n")


def post(d, path, body, expect=200):
    data = body if isinstance(body, bytes) else json.dumps(body).encode()
    req = urllib.request.Request("http://127.0.0.1:%d%s" % (d.http_port, path), data=data, method="POST",
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            status, text = r.status, r.read().decode()
    except urllib.error.HTTPError as e:
        status, text = e.code, e.read().decode()
    if status != expect:
        raise AssertionError("POST %s %r: %d %s" % (path, body, status, text))
    return json.loads(text)


def playback(d):
    return json.loads(d.http_get("/api/playback"))


def drain(sock, quiet_s=1.0, limit_s=60.0):
    """Everything the socket sends until it has been quiet for quiet_s."""
    out = bytearray()
    sock.setblocking(False)
    deadline = time.time() + limit_s
    last = time.time()
    while time.time() < deadline and time.time() - last < quiet_s:
        r, _, _ = select.select([sock], [], [], 0.1)
        if r:
            chunk = sock.recv(65536)
            if not chunk:
                break
            out += chunk
            last = time.time()
    return bytes(out)


def offline_replay(tmp, rec):
    nmea, frames = os.path.join(tmp, "replay.nmea"), os.path.join(tmp, "replay.ping")
    p = subprocess.run([ECHOTWIN, "replay", "--input", rec, "--nmea-out", nmea, "--frames-out", frames,
                        "--frames-format", "ping", "--seed", SEED], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    with open(nmea, "rb") as f1, open(frames, "rb") as f2:
        return f1.read(), f2.read()


class DaemonPlayback(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.rec = os.path.join(cls.tmp.name, "run.rec")
        write_recording(cls.rec)
        cls.expected = offline_replay(cls.tmp.name, cls.rec)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def play_whole(self, speed):
        """The daemon plays the recording (started paused, so both clients are there from the
        first byte); returns (nmea bytes, echogram bytes, seconds from resume to the end)."""
        # As fast as possible outruns any reader: a queue that holds the whole run keeps every frame
        # (the live drop-oldest policy still applies, at the configured limits).
        cfg = os.path.join(self.tmp.name, "deep-queues.json")
        with open(cfg, "w", encoding="ascii") as f:
            json.dump({"schema": "echotwin.daemon/1",
                       "limits": {"echogram_queue_frames": 100000, "echogram_drop_limit": 1000000}}, f)
        with h.Daemon("--config", cfg, "--play", self.rec, "--play-speed", speed, "--play-paused", "--seed", SEED) as d:
            st = playback(d)
            self.assertEqual((st["paused"], st["ended"], st["datagrams_fed"]), (True, False, 0))
            self.assertAlmostEqual(st["start_s"], T0 + 0.02, places=5)
            self.assertAlmostEqual(st["end_s"], T0 + SPAN_S + 0.02, places=5)
            nmea = socket.create_connection(("127.0.0.1", d.tcp_port), timeout=5)
            echo = d.connect_echogram()
            deadline = time.time() + 10
            while time.time() < deadline:
                m = d.metrics()
                if m.get("echotwin_nmea_clients") == 1 and m.get("echotwin_echogram_clients") == 1:
                    break
                time.sleep(0.05)
            t0 = time.monotonic()
            post(d, "/api/playback", {"paused": False})
            deadline = time.time() + 120
            while not playback(d)["ended"] and time.time() < deadline:
                time.sleep(0.02)
            elapsed = time.monotonic() - t0
            st = playback(d)
            self.assertTrue(st["ended"], st)
            self.assertEqual(st["datagrams_fed"], st["datagrams"])
            self.assertAlmostEqual(st["position_s"], st["end_s"], places=5)
            got = drain(nmea), drain(echo)
            nmea.close()
            self.assertTrue(d.alive())
            return got[0], got[1], elapsed

    def test_as_fast_as_possible_and_at_10x_give_the_offline_replay_byte_for_byte(self):
        exp_nmea, exp_frames = self.expected
        self.assertGreater(len(exp_nmea), 1000)
        self.assertGreaterEqual(len(pp.ping_infos(exp_frames)), 70)
        nmea, frames, _ = self.play_whole("asap")
        self.assertEqual(nmea, exp_nmea)
        self.assertEqual(frames, exp_frames)
        nmea, frames, elapsed = self.play_whole("10")
        self.assertEqual(nmea, exp_nmea)
        self.assertEqual(frames, exp_frames)
        self.assertGreaterEqual(elapsed, 0.9 * SPAN_S / 10)

    def test_pause_seek_and_speed_from_the_api(self):
        with h.Daemon("--play", self.rec, "--play-speed", "1", "--seed", SEED) as d:
            echo = d.connect_echogram()
            time.sleep(1.5)
            st = playback(d)
            self.assertFalse(st["paused"])
            self.assertEqual(st["speed"], 1)
            # Real time: the virtual clock has run about as long as the wall clock.
            self.assertGreater(st["position_s"], T0 + 0.5)
            self.assertLess(st["position_s"], T0 + 6.0)
            state = d.state()
            self.assertAlmostEqual(state["t_s"], st["position_s"], delta=1.0)
            self.assertEqual(state["playback"]["file"], self.rec)

            # Pause: the clock stops, and so does the output.
            paused = post(d, "/api/playback", {"paused": True})
            self.assertTrue(paused["paused"])
            drain(echo, quiet_s=0.3)
            p1 = playback(d)["position_s"]
            self.assertEqual(drain(echo, quiet_s=1.2, limit_s=1.5), b"")
            self.assertEqual(playback(d)["position_s"], p1)

            # Seek forward while paused: the state is the recording's at that time.
            target = T0 + 30.0
            st = post(d, "/api/playback", {"seek_s": target})
            self.assertEqual((st["position_s"], st["paused"], st["seeks"]), (target, True, 1))
            state = d.state()
            lat, lon = track(target)
            e, n = h.to_local(state["lat_deg"], state["lon_deg"])
            te, tn = h.to_local(lat, lon)
            self.assertLess(math.hypot(e - te, n - tn), 3.0, "position at the seek time vs the track")
            self.assertAlmostEqual(state["heading_deg"], 90.0, places=3)

            # Refused requests name the key and change nothing.
            before = playback(d)
            for body, key in (({"speed": 0}, "/speed"), ({"speed": "fast"}, "/speed"),
                              ({"seek_s": T0 - 100}, "/seek_s"), ({"paused": "no"}, "/paused"),
                              ({"bogus": 1}, "/bogus"), ({"seek_s": T0 + 1, "seek_by_s": 1}, "/seek_by_s"),
                              ({"seek_s": T0 + 1, "speed": -3}, "/speed")):
                err = post(d, "/api/playback", body, expect=400)
                self.assertTrue(err["error"].startswith(key + ":"), (body, err))
            for raw in (b"[1]", b"{", b"{}"):
                post(d, "/api/playback", raw, expect=400)
            after = playback(d)
            self.assertEqual(before, after)

            # Resume at 5x: pings come from the seek time on.
            post(d, "/api/playback", {"paused": False, "speed": 5})
            time.sleep(1.5)
            frames = drain(echo, quiet_s=0.3, limit_s=2.0)
            pings = pp.ping_infos(frames, whole=False)  # cut off at 2 s while pings still come
            self.assertGreaterEqual(len(pings), 5)
            # Ping times are on the input clock: the sentence times, 20 ms before their receipt.
            self.assertTrue(all(p["t_s"] >= target - 0.021 for p in pings), [p["t_s"] for p in pings])
            self.assertTrue(any(p["flags"] & 1 for p in pings), "pings after the seek have a depth")
            st = playback(d)
            self.assertEqual(st["speed"], 5)
            self.assertGreater(st["position_s"], target + 4.0)

            # Seek back by 25 s: the clock goes back and the pings follow.
            st = post(d, "/api/playback", {"seek_by_s": -25.0, "paused": True})
            back = st["position_s"]
            self.assertLess(back, target)
            state = d.state()
            lat, lon = track(back)
            e, n = h.to_local(state["lat_deg"], state["lon_deg"])
            te, tn = h.to_local(lat, lon)
            self.assertLess(math.hypot(e - te, n - tn), 3.0, "position after seeking back")
            drain(echo, quiet_s=0.3)
            post(d, "/api/playback", {"paused": False, "speed": "asap"})
            deadline = time.time() + 30
            while not playback(d)["ended"] and time.time() < deadline:
                time.sleep(0.05)
            pings = pp.ping_infos(drain(echo, quiet_s=0.5))
            self.assertGreater(len(pings), 20)
            self.assertLess(pings[0]["t_s"], target)
            self.assertTrue(all(b["t_s"] > a["t_s"] for a, b in zip(pings, pings[1:])))
            self.assertTrue(d.alive())

    def test_live_daemon_has_no_playback_and_bad_files_and_flags_are_refused(self):
        with h.Daemon() as d:
            with self.assertRaises(urllib.error.HTTPError) as cm:
                d.http_get("/api/playback")
            self.assertEqual(cm.exception.code, 404)
            self.assertIsNone(d.state()["playback"])
        bad = os.path.join(self.tmp.name, "bad.rec")
        with open(bad, "w", encoding="ascii") as f:
            f.write("#@ t=1797163200.0 lines=1\n%s#@ t=oops lines=1\n$GPHDT,1.0,T*00\n" % h.hdt(1.0).replace("\r", ""))
        daemon = os.path.join(h.BIN, "echotwind")
        p = subprocess.run([daemon, "--play", bad, "--http", "127.0.0.1:0", "--nmea-out", "tcp://127.0.0.1:0",
                            "--echogram-out", "tcp://127.0.0.1:0"], capture_output=True, text=True, timeout=20)
        self.assertEqual(p.returncode, 2, p.stdout + p.stderr)
        self.assertIn(bad + ":3:", p.stdout + p.stderr)
        for args in (["--play", self.rec, "--play-speed", "0"], ["--play", self.rec, "--play-speed", "fast"],
                     ["--play", self.rec, "--play-speed", "0x10"], ["--play", self.rec, "--play-speed", " 5"],
                     ["--play-speed", "2"], ["--play", os.path.join(self.tmp.name, "missing.rec")]):
            p = subprocess.run([daemon] + args, capture_output=True, text=True, timeout=20)
            self.assertNotEqual(p.returncode, 0, args)
            self.assertIn("--play", p.stdout + p.stderr, args)


if __name__ == "__main__":
    unittest.main()
