"""The default scene (scenes/default.json, which the build embeds as the daemon's and the console's
demo scene, cmake/embed_text.cmake) runs at L2 with the clutter model along its route, through
`echotwin render` at the scene's own fidelity against the same scene at L1 (same seed): 240 pings
(two minutes at 10 kn, over the school on the first leg).

- the bubble band under the surface (drawn 0.5-2.5 m below the transducer; compared from 1.6 m,
  where the scene's transmission line has rung down: its ring-down falls about 12 dB per 0.1 m at
  50 kHz from the ceiling at the pulse's end, 0.4 m, and is under L1's noise by 1.5 m) and the
  scattering layer
  (Sv -72 dB at 9-13 m, +-1.5 m of internal wave: 7.5-10 m below the transducer always inside it)
  stand well above (20 dB, as tests/physics/test_seed_scenes.py) L1's noise at the same ranges;
- single fish (5e-4 per m^3 at 6-40 m under the 30 deg beam: about 4 per ping at 30 m of water)
  put an echo 20 dB over L1's in the open water (13 m below the transducer, under the layer, to 1 m
  above the bottom's onset) in most pings; L1 draws none;
- the school (TS -45 dB, 500 fish at 9.5-14.5 m) stands 20 dB over the layer's Sv where the ship
  passes over it;
- the bottom echo is speckled: at L1's peak sample, L2 - L1 varies from ping to ping with a
  standard deviation near fully developed speckle's 5.57 dB (10 log of an exponential variate),
  more than 3 dB: the pings are a footprint-fifth apart (2.6 m against about 10 m), so there are only
  about 240 / 4 independent ones; 3 standard errors of the standard deviation,
  5.57 x 1.05 / sqrt(60) x 3 = 2.3 dB, put it above 3.2 dB.
"""

import json
import math
import os
import statistics
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import echo_render as er  # noqa: E402

PINGS = 240
WELL_ABOVE_DB = 20.0


def mean_db(start, step, pings, lo_m, hi_m):
    ks = [k for k in range(len(pings[0])) if lo_m <= start + k * step < hi_m]
    return 10 * math.log10(sum(er.lin(p[k]) for p in pings for k in ks) / (len(pings) * len(ks)))


# Below the transmission line's pulse and ring-down (see above) and above the route's shallowest
# bottom (3.5 m below the transducer): where the bottom's peak and onset are looked for.
ECHO_FROM_M = 3.0


def echo_ks(p, start, step):
    return [k for k in range(len(p)) if start + k * step >= ECHO_FROM_M]


def onset_m(p, start, step):
    ks = echo_ks(p, start, step)
    top = max(p[k] for k in ks)
    for k in ks:
        if p[k] >= top - 20.0:
            return start + k * step


class DefaultScene(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        er.require_binary()
        cls.tmp = tempfile.mkdtemp(prefix="echotwin-default-scene-")
        cls.path = os.path.join(er.SCENES, "default.json")
        with open(cls.path) as f:
            cls.scene = json.load(f)
        cls.r = {f: er.render_samples(cls.tmp, "default" + f, None, PINGS, fidelity=f, seed=3, scene_path=cls.path)
                 for f in ("L1", "L2")}

    def test_it_runs_at_l2_with_the_clutter_model(self):
        self.assertEqual(self.scene["fidelity"], "L2")
        for key in ("speckle", "layers", "fish", "bubbles"):
            self.assertIn(key, self.scene["phenomena"])

    def test_bubbles_and_layer_above_l1(self):
        for lo, hi, what in ((1.6, 2.5, "bubble band"), (7.5, 10.0, "scattering layer")):
            l1, l2 = mean_db(*self.r["L1"], lo, hi), mean_db(*self.r["L2"], lo, hi)
            print("%s, %.1f-%.1f m: L1 %.1f dB, L2 %.1f dB" % (what, lo, hi, l1, l2))
            self.assertGreater(l2, l1 + WELL_ABOVE_DB, what)

    def test_fish_in_the_open_water_and_the_school(self):
        s, step, p1 = self.r["L1"]
        _, _, p2 = self.r["L2"]
        hits = 0
        for a, b in zip(p1, p2):
            bottom = onset_m(a, s, step)
            ks = [k for k in range(len(a)) if 13.0 <= s + k * step < bottom - 1.0]
            hits += any(b[k] - a[k] > WELL_ABOVE_DB for k in ks)
        print("pings with a fish echo in the open water: %d of %d" % (hits, PINGS))
        self.assertGreater(hits, PINGS // 2)
        ks = [k for k in range(len(p2[0])) if 7.0 <= s + k * step < 12.0]
        school = max(max(p[k] for k in ks) for p in p2)
        self.assertGreater(school, -72.0 + WELL_ABOVE_DB, "no school over the layer")

    def test_the_bottom_is_speckled(self):
        s, step, p1 = self.r["L1"]
        _, _, p2 = self.r["L2"]
        d = []
        for a, b in zip(p1, p2):
            kp = max(echo_ks(a, s, step), key=lambda k: a[k])
            d.append(b[kp] - a[kp])
        sd = statistics.pstdev(d)
        print("bottom peak, L2 - L1: sd %.2f dB" % sd)
        self.assertGreater(sd, 3.2)


if __name__ == "__main__":
    unittest.main()
