"""Deadlines under load (docs/performance.md "Deadlines under load"): echotwind pinned to one CPU
beside busy processes on that CPU, running a ship whose L3 pings need more of the CPU than the
engine thread gets there, keeps every NMEA output tick within its deadline, counts the pings that
miss theirs, degrades by the documented policy (the ship nobody watches computes the depth only)
and steps back when the misses stop, all reported in /metrics and /api/state.

Why the engine starves and the output does not: the daemon runs its engine threads at nice +10
over its io thread (server/daemon.cpp), and Linux weighs nice 0 to nice +10 about 1024 to 110, so
one busy process at nice 0 leaves the engine thread about 110 / (1024 + 110) = 10 % of the CPU
(0.1 s a second) against the 8 pings/s x tens of ms of L3 it is asked for, while the io thread,
asleep between ticks, is woken ahead of them. Depth-only pings run on the io thread itself, so once
the unwatched ship is degraded to the depth only the misses stop (the L3 ping that was running when
the step rose still comes back late and may raise it once more), and after the quiet time (10 s)
the daemon steps back down: the recovery is seen while the load is still there.
"""

import json
import os
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)  # Linux asm-generic/socket.h
OUTPUT_PERIOD_S = 1.0
# server/demand.hpp output_deadline_s: a tick is handed to the sockets within a tenth of its period.
OUTPUT_DEADLINE_S = 0.1 * OUTPUT_PERIOD_S
# The kernel stamps the bytes when loopback delivers them, microseconds after the write; 5 ms
# covers a softirq deferred to ksoftirqd on the busy CPU (one scheduler tick at HZ=250 is 4 ms).
DELIVERY_S = 0.005

SCENE = {
    "schema": "echotwin.scene/1",
    "name": "L3 at 8 pings/s",
    "charts": [{"kind": "builtin"}],
    "device": {"range_m": 50, "max_ping_rate_hz": 8, "output_interval_s": OUTPUT_PERIOD_S},
    "fidelity": "L3",
    # Ten times the default density: about ten times the 2.75 ms of a default L3 ping
    # (docs/performance.md "Echo engine"), so 8 pings/s ask about 0.2 s of CPU a second.
    "phenomena": {"coherent": {"scatterers_per_ping": 200000}},
}

HOGS = 1  # more starve the io thread too, beside the rest of a shared machine


def hog(cpu):
    """A busy process pinned to cpu (nice 0), ended by the test."""
    return subprocess.Popen([sys.executable, "-c", "import os\nos.sched_setaffinity(0, {%d})\nwhile True: pass" % cpu])


class TickReader(threading.Thread):
    """Reads the daemon's NMEA TCP output and keeps the kernel receive time of every DPT."""

    def __init__(self, port):
        super().__init__(daemon=True)
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=5)
        self.sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        self.sock.settimeout(1.0)
        self.dpt_times = []
        self.stop = False
        self.carry = b""

    def run(self):
        while not self.stop:
            try:
                data, anc, _, _ = self.sock.recvmsg(65536, socket.CMSG_SPACE(16))
            except socket.timeout:
                continue
            except OSError:
                return
            if not data:
                return
            t = time.time()
            for level, kind, payload in anc:
                if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS and len(payload) >= 16:
                    sec, nsec = struct.unpack("qq", payload[:16])
                    t = sec + nsec * 1e-9
            self.carry += data
            *lines, self.carry = self.carry.split(b"\r\n")
            for line in lines:
                if line[3:6] == b"DPT":
                    self.dpt_times.append(t)


class DaemonDeadlines(unittest.TestCase):
    def test_starved_daemon_keeps_every_tick_degrades_and_steps_back(self):
        cpus = sorted(os.sched_getaffinity(0))
        if len(cpus) < 2:
            print("skipped: needs 2 CPUs (one for the daemon and its hogs, one for this test)")
            sys.exit(77)
        cpu = cpus[-1]
        with tempfile.TemporaryDirectory() as tmp:
            scene = os.path.join(tmp, "scene.json")
            with open(scene, "w") as f:
                json.dump(SCENE, f)
            d = h.Daemon("--engine-threads", "1", scene=scene, degrade=True)
            d.args = ["taskset", "-c", str(cpu)] + d.args
            hogs = []
            with d:
                stop_feed = threading.Event()

                def feed():
                    while not stop_feed.is_set():
                        d.send(h.gga(50.10, -10.10) + h.hdt(90.0))
                        time.sleep(0.25)

                feeder = threading.Thread(target=feed, daemon=True)
                feeder.start()
                os.sched_setaffinity(0, set(cpus) - {cpu})  # this test and its readers off the busy CPU
                reader = TickReader(d.tcp_port)
                reader.start()
                try:
                    hogs = [hog(cpu) for _ in range(HOGS)]
                    t_start = time.time()
                    # Degrade, recover, degrade again: 1-2 s to the first step, 10 s quiet, the next.
                    recovered = None
                    deadline = t_start + 22.0
                    while time.time() < deadline:
                        m = d.metrics()
                        if m.get("echotwin_degradations_total", 0) >= 1 and m.get("echotwin_recoveries_total", 0) >= 1:
                            recovered = m
                            break
                        time.sleep(0.5)
                    t_end = time.time()
                    state = d.state()
                    m = d.metrics()
                finally:
                    for p in hogs:
                        p.kill()
                        p.wait()
                    stop_feed.set()
                    reader.stop = True
                    os.sched_setaffinity(0, set(cpus))
                reader.join(3)
                reader.sock.close()
                log = d.log.decode(errors="replace")

        fid = state["fidelity"]
        print("fidelity and deadlines after %.1f s of starvation: %s" % (t_end - t_start, json.dumps(fid)))
        self.assertGreater(m["echotwin_ping_deadline_misses_total"], 0, "the starved engine missed no ping deadline: %s" % fid)
        self.assertGreaterEqual(m["echotwin_degradations_total"], 1, fid)
        self.assertIsNotNone(recovered, "no step back within 22 s of starvation: %s\n%s" % (fid, log[-2000:]))
        self.assertGreater(m['echotwin_pings_by_level_total{level="depth_only"}'], 0,
                           "the unwatched ship never fell back to the depth only: %s" % fid)
        self.assertGreater(m['echotwin_pings_by_level_total{level="L3"}'], 0, fid)
        self.assertGreater(fid["degraded_pings"], 0, fid)
        # No tick late by the daemon's own count, nor by the clients' clock.
        self.assertEqual(m["echotwin_output_deadline_misses_total"], 0, fid)
        self.assertLessEqual(fid["deadlines"]["output_late_max_s"], OUTPUT_DEADLINE_S, fid)
        ticks = [t for t in reader.dpt_times if t_start + 1.0 <= t <= t_end - 1.0]
        seconds = int(t_end - 1.0) - int(t_start + 1.0)
        self.assertGreaterEqual(len(ticks), seconds - 1, "ticks lost: %d in %d s" % (len(ticks), seconds))
        # Ship 0 ticks on whole seconds (server/pipeline.hpp schedule_phase(0) = 0).
        late = [t - int(t) for t in ticks if t - int(t) > OUTPUT_DEADLINE_S + DELIVERY_S]
        self.assertEqual(late, [], "ticks received past their deadline (s after the second)")
        for a, b in zip(ticks, ticks[1:]):
            self.assertAlmostEqual(b - a, OUTPUT_PERIOD_S, delta=OUTPUT_DEADLINE_S + DELIVERY_S)


    def test_no_degrade_counts_the_misses_and_keeps_the_level(self):
        """--no-degrade (config "degrade": false): the same starvation, the misses counted, no step."""
        cpus = sorted(os.sched_getaffinity(0))
        if len(cpus) < 2:
            print("skipped: needs 2 CPUs (one for the daemon and its hogs, one for this test)")
            sys.exit(77)
        cpu = cpus[-1]
        with tempfile.TemporaryDirectory() as tmp:
            scene = os.path.join(tmp, "scene.json")
            with open(scene, "w") as f:
                json.dump(SCENE, f)
            d = h.Daemon("--engine-threads", "1", scene=scene)  # the harness's default: --no-degrade
            self.assertIn("--no-degrade", d.args)
            d.args = ["taskset", "-c", str(cpu)] + d.args
            hogs = []
            with d, h.Feed(d, pos=(50.10, -10.10), heading_deg=90.0, period_s=0.25):
                os.sched_setaffinity(0, set(cpus) - {cpu})
                try:
                    hogs = [hog(cpu) for _ in range(HOGS)]
                    deadline = time.time() + 20.0
                    m = d.metrics()
                    while m["echotwin_ping_deadline_misses_total"] < 1:
                        self.assertLess(time.time(), deadline, "the starved engine missed no deadline: %s" % m)
                        time.sleep(0.5)
                        m = d.metrics()
                    # The policy looks once a second and would step up at its first look after a
                    # miss (server/daemon.cpp): two looks' time and a margin.
                    time.sleep(2.5)
                    fid = d.state()["fidelity"]
                    m = d.metrics()
                finally:
                    for p in hogs:
                        p.kill()
                        p.wait()
                    os.sched_setaffinity(0, set(cpus))
        print("fidelity after the misses with --no-degrade: %s" % json.dumps(fid))
        self.assertGreater(fid["deadlines"]["ping_misses"], 0, fid)
        self.assertEqual((fid["degrade_step"], fid["degradations"], fid["degraded_pings"]), (0, 0, 0), fid)
        self.assertEqual(m['echotwin_pings_by_level_total{level="depth_only"}'], 0, fid)
        self.assertEqual(fid["level"], "L3", fid)


if __name__ == "__main__":
    unittest.main()
