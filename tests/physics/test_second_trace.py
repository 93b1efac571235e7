"""Second-trace echoes through the product (docs/model.md "Second-trace echoes").

A bottom P = 457.5 m below the transducer on the 200 m scale at 2 pings/s: the interval T = 0.5 s
(the 2 Hz cap; the window is 2 x 200 / 1500 = 0.27 s) puts the earlier transmission's bottom echo
into the next receive window at the false range P - c S / 2, S the time since that transmission.
The device staggers its transmissions by s = min(0.1 T, T - window) = 0.05 s (odd pings leave s
after their tick), so S alternates T + s = 0.55 s on odd pings and T - s = 0.45 s on even ones:
the false echo lies at 45.0 m, then 120.0 m, while a true bottom stays where it is.

- `echotwin render --samples`: each ping's false echo starts where that ping's S puts it, at the level
  of its true range (the same samples drawn by a window shifted over the true bottom, under the
  TVG of the range it is drawn at instead: 20 log(R_true / R_drawn) + 2 alpha (R_true - R_drawn)
  weaker); the first ping, with no earlier transmission, has none.
- `render`'s detected depth and the live daemon's DPT/DBT: empty on every ping (no false shallow
  depth), while the same scene without the stagger (`device.ping_stagger_fraction: 0`) reports the
  false depth P - c T / 2 = 82.5 m, as an unstaggered sounder does; a true bottom on the same
  scale is still found.
"""

import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
import echo_render as er  # noqa: E402
import echotwin_harness as h  # noqa: E402

DRAFT_M = 2.5
DEPTH_M = 460.0                 # below the surface
P_M = DEPTH_M - DRAFT_M         # 457.5 m below the transducer
C = 1500.0                      # true sound speed (scene water) = the device's setting
T_S, STAGGER_S = 0.5, 0.05      # the 2 Hz cap; min(0.1 T, T - 2 x 200 / 1500)
RANGE_M, SAMPLES = 200.0, 1000  # 0.2 m samples
PULSE_M = C * 1.0e-3 / 2        # the 200 m scale's 1 ms pulse (core/sounder pulse_length_for_range_s)


def francois_garrison_db_per_m(f_hz, t_c=10.0, s_psu=35.0, depth_m=0.0, ph=8.0):
    """Francois & Garrison (1982), acoustics.md §1.3 (the scene's default water: 10 C, 35 psu, pH 8)."""
    f = f_hz / 1000.0
    c = 1412 + 3.21 * t_c + 1.19 * s_psu + 0.0167 * depth_m
    th = 273 + t_c
    a1 = 8.86 / c * 10 ** (0.78 * ph - 5)
    f1 = 2.8 * math.sqrt(s_psu / 35) * 10 ** (4 - 1245 / th)
    a2 = 21.44 * s_psu / c * (1 + 0.025 * t_c)
    p2 = 1 - 1.37e-4 * depth_m + 6.2e-9 * depth_m ** 2
    f2 = 8.17 * 10 ** (8 - 1990 / th) / (1 + 0.0018 * (s_psu - 35))
    p3 = 1 - 3.83e-5 * depth_m + 4.9e-10 * depth_m ** 2
    a3 = 4.937e-4 - 2.59e-5 * t_c + 9.11e-7 * t_c ** 2 - 1.50e-8 * t_c ** 3
    return (a1 * f1 * f * f / (f1 * f1 + f * f) + a2 * p2 * f2 * f * f / (f2 * f2 + f * f) + a3 * p3 * f * f) / 1000.0


def scene(depth_m=DEPTH_M, stagger=None, shift_m=0.0):
    s = er.flat_scene(depth_m, "rock", fidelity="L1", draft_m=DRAFT_M, frequency_hz=50000, beam_width_deg=12.0,
                      range_m=RANGE_M, samples=SAMPLES, ping_rate_hz=2.0)
    s["device"]["gain"] = 9
    if shift_m:
        s["device"]["shift_m"] = shift_m
    if stagger is not None:
        s["device"]["ping_stagger_fraction"] = stagger
    return s


def render(tmp, tag, sc, pings):
    """(range_start_m, step_m, samples per ping, detected depth per ping or None) from `echotwin render`."""
    path = os.path.join(tmp, tag + ".json")
    with open(path, "w") as f:
        json.dump(sc, f)
    out, csv_path = os.path.join(tmp, tag + ".samples"), os.path.join(tmp, tag + ".csv")
    r = subprocess.run([er.EXE, "render", "--scene", path, "--pings", str(pings), "--fidelity", "L1",
                        "--png", os.path.join(tmp, tag + ".png"), "--samples", out, "--csv", csv_path],
                       capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise AssertionError("echotwin render failed (%d): %s" % (r.returncode, r.stderr))
    with open(out) as f:
        rows = [[float(x) for x in line.split(",")] for line in f]
    with open(csv_path) as f:
        det = [float(row["detected_depth_below_transducer_m"]) if row["detected_depth_below_transducer_m"] else None
               for row in csv.DictReader(f)]
    return rows[0][1], rows[0][2], [row[3:] for row in rows], det


def leading_edge(samples, start, step):
    """Range of the first sample within 20 dB of the ping's strongest (the navigational pick's
    backstep, core/detection), when that stands 30 dB over the ping's median (its noise); else None."""
    top = max(samples)
    if top < sorted(samples)[len(samples) // 2] + 30.0:
        return None
    for k, v in enumerate(samples):
        if v >= top - 20.0:
            return start + k * step


class SecondTrace(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        er.require_binary()
        cls.tmp = tempfile.mkdtemp(prefix="echotwin-second-trace-")
        cls.start, cls.step, cls.pings, cls.detected = render(cls.tmp, "staggered", scene(), 7)

    def test_false_echo_is_drawn_where_each_interval_puts_it(self):
        # Ping 0 has no earlier transmission: nothing stands out of its noise.
        self.assertIsNone(leading_edge(self.pings[0], self.start, self.step), "an echo on the first ping")
        for k in range(1, len(self.pings)):
            span = T_S + STAGGER_S if k % 2 else T_S - STAGGER_S
            expected = P_M - C * span / 2  # 45.0 m on odd pings, 120.0 m on even ones
            edge = leading_edge(self.pings[k], self.start, self.step)
            self.assertIsNotNone(edge, "no second-trace echo on ping %d" % k)
            # The -20 dB point of the rise: on a plane one sample at most after the plane's range (the
            # pulse's linear rise reaches 1 % in 1 % of c tau / 2 = 7 mm); the rock's relief (rms
            # h = 0.30 m under this 96 m footprint, docs/model.md "EK60 calibration") smooths the
            # onset, moving the 1 % point about 1.6 h = 0.5 m ahead (a ramp convolved with N(0, h^2));
            # 1 m allowed ahead.
            self.assertGreater(edge, expected - 1.0 - self.step, (k, edge, expected))
            self.assertLess(edge, expected + self.step, (k, edge, expected))

    def test_false_echo_has_the_level_of_its_true_range(self):
        # The same rock drawn as the true bottom, by a window shifted to 312.5-512.5 m (T = 0.733 s,
        # so no earlier transmission's echo reaches the samples compared). Sample k of the odd pings
        # (drawn at R_a = 0.1 + 0.2 k, true range R_a + c (T + s) / 2 = R_a + 412.5) and sample
        # k + 500 of the shifted window (drawn at that true range) hold the same echo intensity;
        # their displayed levels differ by the TVG only.
        start_b, step_b, pings_b, _ = render(self.tmp, "true_bottom", scene(shift_m=312.5), 3)
        self.assertAlmostEqual(start_b, 312.6, places=3)
        alpha = francois_garrison_db_per_m(50000)
        self.assertAlmostEqual(francois_garrison_db_per_m(100000) * 1000, 33.63, delta=0.01)  # acoustics.md §1.3
        a, b = self.pings[1], pings_b[1]
        noise_a = self.pings[0]  # ping 0 of the same scene: no earlier transmission, the L1 noise alone
        # B's noise: the samples of 420-450 m, before its echo, raised by the TVG'd noise's rise to
        # 458 m (20 log(458/420) + 2 alpha 38 m = 1.3 dB; 2 dB taken).
        noise_b = max(b[k] for k in range(len(b)) if 420.0 <= start_b + k * step_b < 450.0) + 2.0
        peak = max(range(len(a)), key=lambda k: a[k])
        r_a = self.start + peak * self.step
        self.assertAlmostEqual(r_a + 412.5, start_b + (peak + 500) * step_b, places=3)
        compared = 0
        for k in range(peak - int(PULSE_M / self.step), peak + int(PULSE_M / self.step)):
            # Only samples where the echo stands 30 dB over the noise in both pings: the noise's share
            # of a sample is then below 10 log(1 + 10^-3) = 0.004 dB.
            if a[k] - noise_a[k] < 30.0 or b[k + 500] - noise_b < 30.0:
                continue
            r = self.start + k * self.step
            expected = -(20 * math.log10((r + 412.5) / r) + 2 * alpha * 412.5)
            # Tolerance: the print rounding of both samples (0.005 dB each) and the noise's share of
            # each (0.004 dB): 0.02 dB, 0.03 taken.
            self.assertAlmostEqual(a[k] - b[k + 500], expected, delta=0.03, msg=(k, r))
            compared += 1
        self.assertGreaterEqual(compared, 3, "the false echo is not 30 dB over the noise anywhere")
        # ... and the false echo is weaker than the bottom would show by that TVG: ~33 dB here.
        self.assertLess(a[peak], b[peak + 500] - 30.0)

    def test_render_reports_no_false_depth(self):
        self.assertEqual(self.detected, [None] * len(self.detected), self.detected)

    def test_without_the_stagger_the_false_depth_is_reported(self):
        # The rejection switched off: every interval is T, the false echo stays at P - c T / 2 and
        # the detector takes it for the bottom (IMO's warning about second-trace depths). Its
        # leading edge within IMO's +-5 m on the 200 m scale (MSC.74(69) Annex 4).
        # The first transmission has no earlier one, so the false echo first shows in the second
        # ping, and the detector's interference rejection takes an echo once the ping before had it
        # too: from the third ping on.
        _, _, _, det = render(self.tmp, "unstaggered", scene(stagger=0.0), 5)
        for d in det[2:]:
            self.assertIsNotNone(d, det)
            self.assertAlmostEqual(d, P_M - C * T_S / 2, delta=5.0)

    def test_true_bottom_on_the_same_scale_is_found(self):
        # 100 m of water (97.5 m below the transducer) with the stagger on: found from the second
        # ping on (the first has nothing to compare with), within IMO's +-5 m on the 200 m scale.
        _, _, _, det = render(self.tmp, "true", scene(depth_m=100.0), 5)
        self.assertIsNone(det[0], det)
        for d in det[1:]:
            self.assertIsNotNone(d, det)
            self.assertAlmostEqual(d, 100.0 - DRAFT_M, delta=5.0)


class SecondTraceDaemon(unittest.TestCase):
    """The live daemon's DPT and DBT over the deep rock: empty fields, never 45 or 120 m; without the
    stagger the false 82.5 m."""

    def setUp(self):
        if not os.path.exists(os.path.join(h.BIN, "echotwind")):
            print("skipped: echotwind is not built")
            sys.exit(77)

    def soundings(self, sc, pings=6):
        """(depth per ping from /api/state, DPT depth fields) once the daemon detects on pings. The
        state is polled every 0.1 s (pings come every 0.5 s), so every ping's sounding is seen: DPT
        goes out once a second, always after a ping of the same parity, so DPT alone could miss the
        pings of the interval that puts the false echo where it is detected."""
        pos = (50.1, -10.05)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "scene.json")
            with open(path, "w") as f:
                json.dump(sc, f)
            with h.Daemon(scene=path) as d:
                stop = threading.Event()
                dpt, detecting = [], threading.Event()
                reader = d.connect_nmea()

                def feed():
                    while not stop.is_set():
                        d.send(h.gga(*pos) + h.hdt(90.0))
                        stop.wait(0.25)

                def read():
                    while not stop.is_set():
                        try:
                            line = h.read_until(reader, lambda l: l.startswith("$SDDPT"), timeout=2)
                        except Exception:
                            continue
                        self.assertTrue(h.checksum_ok(line), line)
                        if detecting.is_set():
                            field = line.split("*")[0].split(",")[1]
                            dpt.append(float(field) if field else None)

                threads = [threading.Thread(target=feed, daemon=True), threading.Thread(target=read, daemon=True)]
                for t in threads:
                    t.start()
                try:
                    per_ping = {}
                    deadline = time.time() + 15.0
                    while time.time() < deadline and (len(per_ping) < pings or len(dpt) < 3):
                        snd = d.state()["sounding"]
                        if snd.get("detected"):
                            detecting.set()
                            per_ping[snd["t_s"]] = snd["depth_below_transducer_m"]
                        time.sleep(0.1)
                finally:
                    stop.set()
                    for t in threads:
                        t.join(3)
                self.assertGreaterEqual(len(per_ping), pings, "the daemon did not ping")
                self.assertGreaterEqual(len(dpt), 3, "no DPT while detecting")
                return [per_ping[t] for t in sorted(per_ping)], dpt

    def test_dpt_gives_no_false_shallow_depth(self):
        pings, dpt = self.soundings(scene())
        self.assertEqual(pings, [None] * len(pings), pings)
        self.assertEqual(dpt, [None] * len(dpt), dpt)

    def test_dpt_without_the_stagger_gives_the_false_depth(self):
        pings, dpt = self.soundings(scene(stagger=0.0))
        false_m = P_M - C * T_S / 2
        for d in pings[1:] + dpt[1:]:
            self.assertTrue(d is not None and abs(d - false_m) <= 5.0, (pings, dpt))


if __name__ == "__main__":
    unittest.main()
