"""Instructor faults read back from what the daemon sends (issue 17): each fault of POST /api/faults
is set on a running daemon and its effect checked in the NMEA DPT on the TCP output and in the
echogram frames on the Ping-protocol TCP port (profile 1300: distance and samples; ping info 30100:
depth, flags, sound-speed setting), not in /api/state.

The ship lies still on the builtin world's flat shallow ground (east -3000 m, about 15.5 m; the
scene below: fidelity L2, no water-column phenomena, so what rises above the noise in the water is
the fault's). What each fault must do (server/faults.hpp, docs/integration.md "Instructor faults"):
- depth_offset, frozen_depth, depth_spikes, lost_bottom act on the sounding a ping produced: the
  DPT and the frames' depth move (or blank), the echo in the samples stays at the real bottom;
- transducer_failure stops transmission: no frames come, the DPT depth field blanks;
- sound_speed_error sets the device's sound speed off the water's: every range the device derives
  from a travel time scales by c_device / c_before, the depth and the bottom echo's place in the
  samples alike, and the frames carry the new setting; 0 gives the device its own setting back;
- interference draws another ship's sounder's pulses into the samples: lines in the water column,
  at a place that moves from ping to ping (their interval is not the ping interval).
"""

import json
import os
import statistics
import sys
import tempfile
import threading
import time
import unittest
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402

SHALLOW = h.to_geo(-3000.0, -3000.0)   # flat: 30 + 15 tanh(-2) = 15.54 m below the surface
DEEP = h.to_geo(3000.0, -3000.0)       # flat: 44.46 m
SCENE = {
    "schema": "echotwin.scene/1",
    "name": "faults read back",
    "ship": {"name": "Training vessel", "keel_draft_m": 3.2},
    "transducer": {"draft_m": 2.5, "frequencies_hz": [50000, 200000], "beam_width_deg": 12.0},
    "charts": [{"kind": "builtin"}],
    # Output every 0.25 s so a change reaches the DPT quickly; range fixed at 50 m.
    "device": {"range_m": 50, "alarm_depth_m": 5.0, "dpt_offset": "keel", "output_interval_s": 0.25,
               "input_timeout_s": 5.0},
    "fidelity": "L2",
}
PING_INTERVAL_MS = 150   # set at the start: a ping every 0.15 s, so each step needs well under a second
SETTLE_S = 0.5   # a fault acts from the next ping: three ping intervals and the output tick cover it


def expected_dpt(pos):
    return h.builtin_depth_m(*pos) - h.DEFAULT_DRAFT_M


class Frames(threading.Thread):
    """Every ping's profile (1300) and ping info (30100) from the echogram port, with arrival time."""

    def __init__(self, sock):
        super().__init__(daemon=True)
        self.reader = pp.Reader(sock)
        self.lock = threading.Lock()
        self.pings = []   # (t, profile, info)
        self.pending = {}

    def run(self):
        while True:
            try:
                msg_id, _, _, payload = self.reader.next(timeout=30)
            except (OSError, TimeoutError, ConnectionError):
                return
            if msg_id == pp.PROFILE:
                p = pp.profile(payload)
                self.pending[p["ping_number"]] = p
            elif msg_id == pp.PING_INFO:
                info = pp.ping_info(payload)
                p = self.pending.pop(info["ping_number"], None)
                if p is not None:
                    with self.lock:
                        self.pings.append((time.time(), p, info))

    def after(self, t0, n=3, timeout=10.0):
        deadline = time.time() + timeout
        while time.time() < deadline:
            with self.lock:
                got = [(p, i) for t, p, i in self.pings if t >= t0]
            if len(got) >= n:
                return got[:n]
            time.sleep(0.05)
        raise AssertionError("only %d pings after the change" % len(got))

    def count_after(self, t0):
        with self.lock:
            return len([1 for t, _, _ in self.pings if t >= t0])


def post(port, body):
    req = urllib.request.Request("http://127.0.0.1:%d/api/faults" % port, data=json.dumps(body).encode(), method="POST",
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=5) as r:
        return json.loads(r.read())


def sample_range_m(p, k):
    """Range below the transducer of sample k's centre (docs/protocol.md: samples evenly over the
    scan, the first closest to the transducer)."""
    n = len(p["samples"])
    return (p["scan_start_mm"] + (k + 0.5) * p["scan_length_mm"] / n) / 1000.0


def bottom_echo_m(p):
    """Where the bottom echo is in the samples: the strongest sample beyond the transmit pulse
    (first 2 m) and its ring-down."""
    s = p["samples"]
    first = next(k for k in range(len(s)) if sample_range_m(p, k) > 2.0)
    k = max(range(first, len(s)), key=lambda i: s[i])
    return sample_range_m(p, k)


def water_column(p, bottom_m):
    """The samples between 2 m below the transducer and 2 m above the bottom echo."""
    return [v for k, v in enumerate(p["samples"]) if 2.0 < sample_range_m(p, k) < bottom_m - 2.0]


class FaultsInOutputs(unittest.TestCase):
    def test_each_fault_in_nmea_and_echogram(self):
        tmp = tempfile.mkdtemp(prefix="echotwin_faults_out_")
        scene = os.path.join(tmp, "scene.json")
        with open(scene, "w") as f:
            json.dump(SCENE, f)
        with h.Daemon(scene=scene) as d, h.Feed(d, pos=SHALLOW) as feed:
            frames, dpt = Frames(d.connect_echogram(timeout=30)), h.NmeaLines(d)
            frames.start()
            self.faults_read_back(d, feed, frames, dpt)

    def faults_read_back(self, d, feed, frames, dpt):
        d.wait_for(lambda s: s["sounding"]["depth_below_transducer_m"] is not None, what="a sounding")
        port = d.http_port
        req = urllib.request.Request("http://127.0.0.1:%d/api/settings" % port, method="PUT",
                                     data=json.dumps({"ping_interval_ms": PING_INTERVAL_MS}).encode(),
                                     headers={"Content-Type": "application/json"})
        urllib.request.urlopen(req, timeout=5).close()

        # Baseline: the depth IMO's accuracy allows of the chart's truth, the echo at that depth.
        base = frames.after(time.time() + SETTLE_S, n=6)
        step_m = base[0][0]["scan_length_mm"] / 1000.0 / len(base[0][0]["samples"])
        truth = expected_dpt(SHALLOW)
        tol = h.imo_tolerance_m(truth)
        d0 = statistics.median(p["distance_mm"] / 1000.0 for p, _ in base)
        self.assertAlmostEqual(d0, truth, delta=tol)
        echo0 = statistics.median(bottom_echo_m(p) for p, _ in base)
        # The strongest sample lies within the bottom echo: from the leading edge the detector
        # reads to a pulse length and the beam's footprint behind it (a few samples).
        self.assertAlmostEqual(echo0, d0, delta=1.0)
        column_max0 = max(max(water_column(p, echo0)) for p, _ in base)
        c_setting0 = base[0][1]["sound_speed_mps"]
        self.assertEqual(c_setting0, 1500.0)  # the scene's device setting (IMO default)
        for v in dpt.after(time.time() + SETTLE_S, n=2):
            self.assertAlmostEqual(v, truth, delta=tol)

        def sounding_fault(body, want_m, what):
            t = time.time()
            post(port, body)
            pings = frames.after(t + SETTLE_S)
            for p, info in pings:
                self.assertAlmostEqual(p["distance_mm"] / 1000.0, want_m, delta=0.001 + 0.005, msg=what)
                self.assertAlmostEqual(info["depth_below_transducer_m"], want_m, delta=1e-3, msg=what)
                # The echo is where the bottom is: the fault is the digitised depth's.
                self.assertAlmostEqual(bottom_echo_m(p), echo0, delta=2 * step_m + 0.5, msg=what)
            for v in dpt.after(t + SETTLE_S, n=2):
                self.assertAlmostEqual(v, want_m, delta=0.006, msg=what)   # DPT: 2 decimals
            return pings

        # The offset and the spikes are exact on the sounding (server/faults.cpp), so they are
        # checked against this run's own unfaulted depth, to the profile's 1 mm.
        sounding_fault({"fault": "depth_offset", "args": {"offset_m": 7.5}}, d0 + 7.5, "depth_offset")
        post(port, {"fault": "depth_offset", "args": {"offset_m": 0}})
        sounding_fault({"fault": "depth_spikes", "args": {"probability": 1.0, "size_m": 4.0}}, d0 - 4.0, "depth_spikes")
        post(port, {"fault": "depth_spikes", "args": {"probability": 0.0}})

        # Frozen: the depth holds while the ship moves to the deep flat; the echo goes with it.
        time.sleep(SETTLE_S)
        frozen = post(port, {"fault": "frozen_depth", "args": {"on": True}})["frozen_depth_below_transducer_m"]
        self.assertAlmostEqual(frozen, d0, delta=2 * step_m)
        feed.pos = DEEP
        deep = expected_dpt(DEEP)
        t = time.time()
        for p, info in frames.after(t + 2 * SETTLE_S):
            self.assertAlmostEqual(p["distance_mm"] / 1000.0, frozen, delta=0.001)
            self.assertAlmostEqual(bottom_echo_m(p), deep, delta=1.0 + h.imo_tolerance_m(deep))
        for v in dpt.after(t + 2 * SETTLE_S, n=2):
            self.assertAlmostEqual(v, frozen, delta=0.006)
        post(port, {"fault": "frozen_depth", "args": {"on": False}})
        t = time.time()
        for p, _ in frames.after(t + SETTLE_S):
            self.assertAlmostEqual(p["distance_mm"] / 1000.0, deep, delta=h.imo_tolerance_m(deep))
        feed.pos = SHALLOW
        frames.after(time.time() + SETTLE_S)

        # Lost bottom: no depth in the frames (0 mm, confidence 0, flag 0 clear) nor in the DPT;
        # the echo is still in the samples.
        t = time.time()
        post(port, {"fault": "lost_bottom", "args": {"on": True}})
        for p, info in frames.after(t + SETTLE_S):
            self.assertEqual((p["distance_mm"], p["confidence_pct"]), (0, 0))
            self.assertEqual(info["flags"] & 1, 0)
            self.assertAlmostEqual(bottom_echo_m(p), echo0, delta=2 * step_m + 0.5)
        self.assertEqual(dpt.after(t + SETTLE_S, n=2), [None, None])
        post(port, {"fault": "lost_bottom", "args": {"on": False}})

        # Transducer failure: transmission off, so no frames at all; the DPT blanks (after three
        # ping intervals, server/pipeline.hpp current_sounding). Clearing brings the pings back.
        post(port, {"fault": "transducer_failure", "args": {"failed": True}})
        time.sleep(SETTLE_S)
        t = time.time()
        time.sleep(1.0)
        self.assertEqual(frames.count_after(t), 0, "frames while the transducer has failed")
        self.assertEqual(dpt.after(t, n=2), [None, None])
        post(port, {"fault": "transducer_failure", "args": {"failed": False}})
        t = time.time()
        for p, _ in frames.after(t + SETTLE_S, n=2):
            self.assertAlmostEqual(p["distance_mm"] / 1000.0, d0, delta=2 * step_m)

        # Sound-speed error: the device's c is the water's + 150 m/s; every range it derives
        # from a travel time scales by c_device / c_before (t = 2 d / c_water is unchanged), the
        # sounding and the echo's place in the samples alike. Each is quantised to a sample
        # step, so the expected value carries two steps of slack.
        t = time.time()
        post(port, {"fault": "sound_speed_error", "args": {"error_mps": 150.0}})
        pings = frames.after(t + SETTLE_S)
        c1 = pings[0][1]["sound_speed_mps"]
        self.assertGreater(c1, c_setting0 + 100.0)  # water (about 1490) + 150
        scale = c1 / c_setting0
        for p, info in pings:
            self.assertAlmostEqual(info["sound_speed_mps"], c1, places=3)
            self.assertAlmostEqual(p["distance_mm"] / 1000.0, d0 * scale, delta=2 * step_m)
            self.assertAlmostEqual(bottom_echo_m(p), echo0 * scale, delta=2 * step_m)
        for v in dpt.after(t + SETTLE_S, n=2):
            self.assertAlmostEqual(v, d0 * scale, delta=2 * step_m)
        t = time.time()
        post(port, {"fault": "sound_speed_error", "args": {"error_mps": 0.0}})
        for p, info in frames.after(t + SETTLE_S):
            self.assertEqual(info["sound_speed_mps"], c_setting0)   # the device's own setting again
            self.assertAlmostEqual(p["distance_mm"] / 1000.0, d0, delta=2 * step_m)

        # Interference: another sounder's pulses every 23 ms (about three in each receive window
        # of 2 x 50 m / c = 67 ms) at 40 dB, far above anything of the quiet scene: lines the quiet
        # pings had not, at places that move from ping to ping. "Above" is against the quiet
        # pings' envelope (each sample's maximum over the baseline, which holds the bottom echo and
        # its second trace) by 64 steps: 20 dB on the profile's 80 dB over 255 steps.
        n = len(base[0][0]["samples"])
        # (widened by two samples each way: a ping's bottom edge may fall one sample either side)
        envelope = [max(max(p["samples"][max(0, k - 2):k + 3]) for p, _ in base) for k in range(n)]
        loud = lambda p: [k for k, v in enumerate(p["samples"]) if v >= envelope[k] + 64]  # noqa: E731
        # The switch rebuilds the ship's engine (server/faults.cpp); pings already queued keep the
        # old one, so the test waits (up to 5 s) for the first ping that shows the change, then
        # holds the next ones to it.
        def first_ping_where(pred, t0, what):
            deadline = time.time() + 5.0
            while time.time() < deadline:
                with frames.lock:
                    hit = next((tp for tp, p, _ in frames.pings if tp >= t0 and pred(p)), None)
                if hit is not None:
                    return hit
                time.sleep(0.05)
            raise AssertionError("no ping %s within 5 s; the daemon's fidelity: %s" % (what, d.state()["fidelity"]))
        t = time.time()
        post(port, {"fault": "interference", "args": {"on": True, "interval_s": 0.023, "level_db": 40}})
        t_on = first_ping_where(lambda p: loud(p), t, "with interference lines")
        lines = []
        for p, _ in frames.after(t_on + 0.001, n=4):
            self.assertTrue(loud(p), "no interference line above the quiet pings' envelope: %s" % p["samples"])
            lines.append(tuple(loud(p)))
        self.assertGreater(len(set(lines)), 1, "the lines stand still: %s" % lines)
        t = time.time()
        post(port, {"fault": "interference", "args": {"on": False}})
        t_off = first_ping_where(lambda p: not loud(p), t, "without lines")
        for p, _ in frames.after(t_off + 0.001, n=4):
            self.assertEqual(loud(p), [], "lines after interference off")
        post(port, {"fault": "clear"})


if __name__ == "__main__":
    unittest.main()
