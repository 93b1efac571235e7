"""The two chart inputs test_chart_inputs.py leaves out, each changed alone, through `echotwin render`
and `echotwin replay` (the daemon's pipeline and engine wiring): the seabed's slope and the tide.
Identical output for different inputs fails; and each moves the echo as the geometry says.

A stationary ship (render: speed 0 at the route's first waypoint; replay: a recording of GGA + HDT
at the same place) over a route_depths chart 32.5 m below chart datum at the ship, transducer
2.5 m down: H = 30 m of water below it, 50 kHz, 12 deg beam, L1, 50 m scale (0.05 m samples).

- Slope: the chart's two points 0.004 deg of latitude apart (445 m), 7.7 and 42.8 m deep, the ship
  half-way: by route_depths' sinusoidal law the same 32.5 m under it, a slope of 5.0 deg. The closest
  seabed point is the foot of the perpendicular, beta off the vertical, inside the 6 deg half
  beam: the geometric depth (render's true_depth_below_transducer_m) is H cos(beta) = 29.886 m
  against 30.000 m. The echo changes (it starts H (1 - cos beta) = 0.114 m earlier, and the beam
  meets the plane at 5 deg instead of along its normal).
- Tide: the scene's `tide` 1.5 m above chart datum: H = 31.5 m; the geometric depth and the echo's
  onset both move 1.5 m (30 samples) deeper.
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "integration"))
import seabed_integral as si  # noqa: E402
from test_chart_inputs import record_file, replay_frames  # noqa: E402

SHIP = (50.01, -10.0)
DRAFT_M, DATUM_DEPTH_M = 2.5, 32.5
H_M = DATUM_DEPTH_M - DRAFT_M


def meridian_m_per_deg(lat_deg):
    """WGS84 meridian arc per degree of latitude: pi a (1 - e^2) / (180 (1 - e^2 sin^2 lat)^1.5)."""
    a, e2 = 6378137.0, 6.69437999014e-3
    s = math.sin(math.radians(lat_deg))
    return math.pi * a * (1 - e2) / (180.0 * (1 - e2 * s * s) ** 1.5)


# route_depths joins two points by the seed's law D = D1 + (D2 - D1) sin(pi t / 2) (t the fraction
# of the leg, core/chart/route_depth_source.hpp), so its slope is atan((D2 - D1) pi / (2 L)
# cos(pi t / 2)). Half-way along a leg of L = 0.004 deg of latitude (445 m), D2 - D1 = 35.05 m:
# D = D1 + 0.7071 x 35.05 = 32.5 m and a slope of 5.0 deg.
SLOPE_RUN_DEG = 0.004
SLOPE_LEG_M = SLOPE_RUN_DEG * meridian_m_per_deg(SHIP[0])
SLOPE_RISE_M = math.tan(math.radians(5.0)) * 2 * SLOPE_LEG_M / (math.pi * math.cos(math.pi / 4))
BETA = math.atan(SLOPE_RISE_M * math.pi / (2 * SLOPE_LEG_M) * math.cos(math.pi / 4))
SLOPE_D1_M = DATUM_DEPTH_M - SLOPE_RISE_M * math.sin(math.pi / 4)


def scene(points, tide_m=None):
    s = {"schema": "echotwin.scene/1", "fidelity": "L1",
         "transducer": {"draft_m": DRAFT_M, "frequencies_hz": [50000], "beam_width_deg": 12.0},
         "charts": [{"kind": "route_depths", "points": points, "sediment": "medium-sand", "corridor_half_width_m": 500}],
         "device": {"range_m": 50, "gain": 0, "sound_speed_mps": 1500, "samples_per_ping": 1000},
         "water": {"sound_speed_mps": 1500},
         "route": {"speed_kn": 0.0, "loop": False, "waypoints": [list(SHIP), [SHIP[0] + 0.02, SHIP[1]]]}}
    if tide_m is not None:
        s["tide"] = {"height_above_chart_datum_m": tide_m}
    return s


FLAT = [[SHIP[0] - 0.02, SHIP[1], DATUM_DEPTH_M], [SHIP[0] + 0.02, SHIP[1], DATUM_DEPTH_M]]
SLOPED = [[SHIP[0] - SLOPE_RUN_DEG / 2, SHIP[1], SLOPE_D1_M], [SHIP[0] + SLOPE_RUN_DEG / 2, SHIP[1], SLOPE_D1_M + SLOPE_RISE_M]]


def onset_m(start, step, db):
    """Range of the first sample within 20 dB of the ping's strongest (the leading edge)."""
    top = max(db)
    for k, v in enumerate(db):
        if v >= top - 20.0:
            return start + k * step


class SlopeAndTide(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        si.require_binaries("echotwin")
        cls.tmp = tempfile.mkdtemp(prefix="echotwin-slope-tide-")
        cls.rec = os.path.join(cls.tmp, "stationary.rec")
        record_file(cls.rec, *SHIP)
        cls.flat = cls.both("flat", scene(FLAT))

    @classmethod
    def both(cls, tag, sc):
        """(render's csv rows, render's samples, replay's frames with an echo) of one scene."""
        path = os.path.join(cls.tmp, tag + ".json")
        with open(path, "w") as f:
            json.dump(sc, f)
        rows, samples = si.render(sc, 4, "L1", tmp=cls.tmp)
        frames = [p for p in replay_frames(path, cls.rec, os.path.join(cls.tmp, tag + ".frames")) if p[0]["flags"] & 8]
        assert len(frames) >= 6, "replay gave %d echo frames" % len(frames)
        return rows, samples, frames

    def check_changed(self, other, what):
        rows_a, samples_a, frames_a = self.flat
        rows_b, samples_b, frames_b = other
        self.assertTrue(samples_a[-1][2] != samples_b[-1][2], "render: %s changed nothing" % what)
        self.assertTrue(frames_a[-1][1]["pwr_results"] != frames_b[-1][1]["pwr_results"], "replay: %s changed nothing" % what)

    def chart_at_ship(self, tag):
        """The chart's own depth and slope at the ship (`echotwin chart depth --scene`)."""
        r = subprocess.run([si.ECHOTWIN, "chart", "depth", "--scene", os.path.join(self.tmp, tag + ".json"), "--at",
                            "%.6f,%.6f" % SHIP], capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        return json.loads(r.stdout.splitlines()[0])

    def test_slope_changes_the_echo(self):
        self.assertAlmostEqual(math.degrees(BETA), 5.0, delta=0.01)
        sloped = self.both("sloped", scene(SLOPED))
        # The chart says what the law says (within 1 % of the slope: its earth model's leg length
        # and ours), and the engine is checked against the chart's own slope.
        chart = self.chart_at_ship("sloped")
        self.assertAlmostEqual(chart["depth_m"], DATUM_DEPTH_M, delta=0.001)
        self.assertAlmostEqual(chart["slope_deg"], 5.0, delta=0.05)
        beta = math.radians(chart["slope_deg"])
        self.check_changed(sloped, "the slope")
        # The geometric depth: exact geometry (the plane's distance) on the chart's depth and slope.
        # 2 mm: render's 1 mm print, and the corridor grid's bilinear interpolation of the curved leg
        # (h^2 / 8 x D'' = 1 mm over 5 m nodes, D'' = (D2 - D1) (pi / 2L)^2 sin(pi/4) = 3e-4 / m).
        for r in self.flat[0]:
            self.assertAlmostEqual(float(r["true_depth_below_transducer_m"]), H_M, delta=0.002)
        for r in sloped[0]:
            self.assertAlmostEqual(float(r["true_depth_below_transducer_m"]), H_M * math.cos(beta), delta=0.002)
        # The leading edge 0.114 m earlier: two samples of 0.05 m, within one sample either way.
        d = onset_m(*self.flat[1][-1]) - onset_m(*sloped[1][-1])
        self.assertAlmostEqual(d, H_M * (1 - math.cos(beta)), delta=0.05 + 1e-9)

    def test_tide_changes_the_echo(self):
        tide = self.both("tide", scene(FLAT, tide_m=1.5))
        self.check_changed(tide, "the tide")
        for r in tide[0]:
            self.assertAlmostEqual(float(r["true_depth_below_transducer_m"]), H_M + 1.5, delta=0.002)
        # The whole echo moves 1.5 m (30 samples): the leading edge within a sample of it.
        d = onset_m(*tide[1][-1]) - onset_m(*self.flat[1][-1])
        self.assertAlmostEqual(d, 1.5, delta=0.05 + 1e-9)
        # Replay: its detected depth (echotwin_ping_info) follows the tide, IMO's +-2.5 % of 31.5 m.
        flat_depths = [p[0]["depth_below_transducer_m"] for p in self.flat[2][2:]]
        tide_depths = [p[0]["depth_below_transducer_m"] for p in tide[2][2:]]
        for a, b in zip(flat_depths, tide_depths):
            self.assertAlmostEqual(b - a, 1.5, delta=0.025 * (H_M + 1.5), msg=(flat_depths, tide_depths))


if __name__ == "__main__":
    unittest.main()
