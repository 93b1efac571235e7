"""The transducer's lever arm under roll and pitch, through `echotwin render --input` and the live
daemon: the arm (scene `transducer.lever_arm_m` fwd, stbd, down) turns with the ship about the
position reference point, so the face rises or sinks, and the depth below it changes by as much.

Flat seabed 32.5 m below chart datum (a route_depths chart), draft 2.5 m: 30.0 m below an upright
transducer. The attitude comes in PASHR (roll + starboard down, pitch + bow up), the position in GGA.
With the arm a = (fwd, stbd, down) rotated by roll r then pitch p (core/geo transducer_position),
the face rises by
    rise = down - (-fwd sin p + (stbd sin r + down cos r) cos p)
so it lies H = 30 + rise above the seabed, and the engine's geometric depth (render's
true_depth_below_transducer_m, the slant range to the closest seabed point inside the beam) is
H / cos(max(0, tilt - 6 deg)), cos(tilt) = cos r cos p for the 12 deg beam tilted by the attitude.
That column is exact geometry (1 mm, well above float rounding); the detected depth must hold to
IMO MSC.74(69)'s 2.5 % (0.75 m here) of it. The daemon's DPT likewise, for the cases whose rise
(+-2.6 m, -1.7 m) is over twice that: without the arm's vertical part they would read 30.0 m.
"""

import math
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(__file__)
sys.path.insert(0, HERE)
import flat_route as fr  # noqa: E402
import seabed_integral as si  # noqa: E402
import echotwin_harness as h  # noqa: E402

A, B = [50.0, -10.0], [50.02, -10.0]
AT = (50.01, -10.0)  # on the route_depths line, far inside its 500 m corridor
HALF_BEAM_DEG = 6.0

CASES = [  # (fwd, stbd, down, roll, pitch)
    (30.0, 0.0, 0.0, 0.0, 0.0),
    (30.0, 0.0, 0.0, 0.0, 5.0),     # the case: 30 sin 5 deg = 2.61 m up
    (30.0, 0.0, 0.0, 0.0, -5.0),
    (0.0, 10.0, 0.0, 10.0, 0.0),    # starboard arm, starboard down: 1.74 m deeper
    (0.0, 0.0, 10.0, 10.0, 0.0),    # 10 m below the reference point: 0.15 m up
    (20.0, -5.0, 8.0, -6.0, 3.0),
]


def rise_m(fwd, stbd, down, roll, pitch):
    r, p = math.radians(roll), math.radians(pitch)
    z1 = stbd * math.sin(r) + down * math.cos(r)
    z2 = -fwd * math.sin(p) + z1 * math.cos(p)
    return down - z2


def expected_depth_m(case):
    fwd, stbd, down, roll, pitch = case
    hgt = 30.0 + rise_m(*case)
    tilt = math.degrees(math.acos(math.cos(math.radians(roll)) * math.cos(math.radians(pitch))))
    return hgt / math.cos(math.radians(max(0.0, tilt - HALF_BEAM_DEG)))


def scene(case, fidelity="L1"):
    fwd, stbd, down, _, _ = case
    return fr.scene(A, B, 32.5, 2.5, 50000, 10, fidelity=fidelity,
                    transducer={"beam_width_deg": 12.0, "lever_arm_m": {"fwd": fwd, "stbd": stbd, "down": down}})


class LeverArm(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        si.require_binaries("echotwin", "echotwind")
        cls.tmp = tempfile.mkdtemp(prefix="echotwin-lever-")

    def test_render_depth_follows_the_arm(self):
        for i, case in enumerate(CASES):
            log = os.path.join(self.tmp, "att-%d.nmea" % i)
            with open(log, "w") as f:
                for k in range(24):
                    t = 12 * 3600 + 0.25 * k
                    f.write(h.gga(AT[0], AT[1], fr.hhmmss(t)) + fr.pashr(t, 0.0, case[3], case[4]))
            want = expected_depth_m(case)
            for r in fr.rendered_rows(self, scene(case), self.tmp, extra=("--input", log)):
                self.assertAlmostEqual(float(r["true_depth_below_transducer_m"]), want, delta=1e-3, msg=str(case))
                self.assertAlmostEqual(float(r["detected_depth_below_transducer_m"]), want, delta=0.025 * want, msg=str(case))

    def test_daemon_dpt_follows_the_arm(self):
        cases = [c for c in CASES if abs(expected_depth_m(c) - expected_depth_m((0, 0, 0, c[3], c[4]))) > 1.5]
        self.assertGreaterEqual(len(cases), 3)
        for case in cases:
            want = expected_depth_m(case)
            _, seen = fr.daemon_dpts(
                self, scene(case), os.path.join(self.tmp, "daemon-%d.json" % CASES.index(case)),
                lambda t: h.gga(AT[0], AT[1], fr.hhmmss(t)) + fr.pashr(t, 0.0, case[3], case[4]),
                lambda s: s["pitch_deg"] is not None and abs(s["pitch_deg"] - case[4]) < 0.01
                and s["roll_deg"] is not None and abs(s["roll_deg"] - case[3]) < 0.01, "attitude %s" % (case,))
            # The newest, after the tracker has settled on the attitude.
            self.assertAlmostEqual(seen[-1], want, delta=0.025 * want, msg="%s: DPT %s, want %.2f" % (case, seen, want))


if __name__ == "__main__":
    unittest.main()
