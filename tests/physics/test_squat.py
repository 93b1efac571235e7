"""Squat through the product (docs/model.md "Squat"): Barrass's maximum squat in open water,
S_max = C_b V_k^2 / 100 m, in full up to h/T = 1.4 and faded linearly to nothing at h/T = 2.0,
sinks the transducer with the ship, so the depth below it falls by S.

- `echotwin render` along a route at 8 kn over flat water (route_depths), keel draft T = 8 m,
  transducer 7.5 m, C_b = 0.8: S = 0.8 x 64 / 100 = 0.512 m at h = 10.5 m (h/T = 1.31, full),
  0.512 x (2 - 1.75) / 0.6 = 0.213 m at h = 14 m, 0 at h = 20 m (h/T 2.5). The engine's geometric
  depth (true_depth_below_transducer_m: exact geometry, 1 mm) and the detected depth (the same echo
  moved by S: within a sample, 1 cm on the 10 m scale... 2 cm on 20 m) fall by S against the same
  scene without `ship.squat`.
- The live daemon's chart-only sounding (fidelity "auto", nobody watching the echogram: the depth
  from the chart, no engine) places the transducer as the echo does: the lever arm's rise under
  pitch (30 m forward at 5 deg bow up: 30 sin 5 deg = 2.61 m up), the heave (+0.4 m up) and the
  squat (8 kn in 13 m of water, h/T = 1.625: 0.512 x 0.625 = 0.320 m). DPT (depth below the
  transducer) = 13 - (7.5 - 0.4 - 2.61 + 0.32) = 8.19 m, where the upright draft alone gives 5.5 m.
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

A, B = [50.0, -10.0], [50.0, -9.9]
KEEL_M, DRAFT_M, CB, SPEED_KN = 8.0, 7.5, 0.8, 8.0


def barrass_m(depth_m, cb=CB, v_kn=SPEED_KN, keel_m=KEEL_M):
    fade = min(1.0, max(0.0, (2.0 - depth_m / keel_m) / 0.6))
    return cb * v_kn ** 2 / 100.0 * fade


def scene(depth_m, squat, range_m=20, **extra):
    ship = {"keel_draft_m": KEEL_M}
    if squat:
        ship["squat"] = {"block_coefficient": CB}
    s = fr.scene(A, B, depth_m, DRAFT_M, 200000, SPEED_KN, range_m=range_m, device={"max_ping_rate_hz": 2}, ship=ship)
    s.update(extra)
    return s


class Squat(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        si.require_binaries("echotwin", "echotwind")
        cls.tmp = tempfile.mkdtemp(prefix="echotwin-squat-")

    def test_render_depth_falls_by_the_squat(self):
        for depth in (10.5, 14.0, 20.0):
            s = barrass_m(depth)
            rows = {on: fr.rendered_rows(self, scene(depth, on), self.tmp) for on in (False, True)}
            for off, with_squat in zip(rows[False], rows[True]):
                upright = float(off["true_depth_below_transducer_m"])
                self.assertAlmostEqual(upright, depth - DRAFT_M, delta=1e-3)
                self.assertAlmostEqual(float(with_squat["true_depth_below_transducer_m"]), depth - DRAFT_M - s, delta=1e-3,
                                       msg="h = %.1f m" % depth)
                # The same echo moved by S: its pick moves by S within two 2 cm samples.
                moved = float(off["detected_depth_below_transducer_m"]) - float(with_squat["detected_depth_below_transducer_m"])
                self.assertAlmostEqual(moved, s, delta=0.04, msg="h = %.1f m" % depth)

    def test_chart_only_sounding_places_the_transducer_as_the_echo(self):
        depth, heave, pitch, fwd = 13.0, 0.4, 5.0, 30.0
        rise = fwd * math.sin(math.radians(pitch))
        want = depth - (DRAFT_M - heave - rise + barrass_m(depth))
        sc = scene(depth, True, fidelity="auto", accuracy={"depth_error_m": 0.1, "echo_level_error_db": 0.5})
        sc["transducer"]["lever_arm_m"] = {"fwd": fwd}
        at = (50.0, -9.95)

        def datagram(t):
            return (h.gga(at[0], at[1], fr.hhmmss(t)) + h.hdt(90.0)
                    + h.sentence("GPVTG,90.0,T,,M,%.1f,N,%.1f,K,A" % (SPEED_KN, SPEED_KN * 1.852))
                    + fr.pashr(t, 90.0, 0.0, pitch, heave))

        s, seen = fr.daemon_dpts(self, sc, os.path.join(self.tmp, "daemon.json"), datagram,
                                 lambda s: s["fidelity"]["pings_by_level"]["depth_only"] >= 3 and s["pitch_deg"] is not None
                                 and abs(s["pitch_deg"] - pitch) < 0.01 and s["heave_m"] is not None, "depth-only pings")
        self.assertEqual(s["fidelity"]["level"], "depth_only")
        # DPT carries two decimals: 0.005 m of rounding, and the tracker's heave and pitch as sent.
        self.assertAlmostEqual(seen[-1], want, delta=0.011, msg="DPT %s, want %.3f (upright draft: %.2f)"
                               % (seen, want, depth - DRAFT_M))


if __name__ == "__main__":
    unittest.main()
