"""The seed-figure scenes draw their figure's phenomenon at L2, not only in their L0 image: each
scene, rendered by `echotwin render` at L1 and at L2 with the same seed, shows at L2 what the
paper's figure shows, well above the L1 rendition's level at the same ranges.

- Fig. 13 (bubbles): the wind-driven bubble layer under the surface (phenomena.bubbles; Sv
  -50 dB at the surface at 10 m/s, falling 1/e per 3 m) fills the first metres below the
  transducer, where L1 draws the noise floor only.
- Fig. 14 (interference): another sounder's pulses cross the water column as lines in some pings
  (its 0.37 s interval against our 0.5 s pings: one ping in ten crosses the water column), 25 dB
  above the reference.
- Fig. 15 (fish and reverberation): a scattering layer (Sv -72 dB) and a school of fish (TS
  -45 dB) at 9-18 m, plus single fish.

"Well above" is 20 dB: each phenomenon is designed tens of dB over the TVG'd noise L1 shows there
(the noise floor of these scenes is below -100 dB at gain 5-7), and 20 dB is a level difference a
trainee sees as several colour steps on the FE-800 palette (3 dB per step).
"""

import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echo_render as er  # noqa: E402

WELL_ABOVE_DB = 20.0
PINGS = 60


def render_pair(tmp, name):
    path = os.path.join(er.SCENES, name + ".json")
    out = {}
    for f in ("L1", "L2"):
        out[f] = er.render_samples(tmp, name + f, None, PINGS, fidelity=f, seed=3, scene_path=path)
    return out


def mean_db(start, step, pings, lo_m, hi_m):
    ks = [k for k in range(len(pings[0])) if lo_m <= start + k * step < hi_m]
    return 10 * math.log10(sum(er.lin(p[k]) for p in pings for k in ks) / (len(pings) * len(ks)))


class SeedScenes(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        er.require_binary()
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_fig13_bubble_layer_under_the_surface(self):
        r = render_pair(self.tmp.name, "seed_fig13_bubbles")
        # 0.5-5 m below the transducer (3-7.5 m below the surface): the layer's top.
        l1 = mean_db(*r["L1"], 0.5, 5.0)
        l2 = mean_db(*r["L2"], 0.5, 5.0)
        print("Fig. 13, 0.5-5 m: L1 %.1f dB, L2 %.1f dB" % (l1, l2))
        self.assertGreater(l2, l1 + WELL_ABOVE_DB)
        # ... and it is a layer that fades with depth, not a uniform lift: 10 dB weaker 5 m lower.
        self.assertGreater(l2, mean_db(*r["L2"], 5.0, 10.0) + 5.0)

    def test_fig14_interference_lines(self):
        r = render_pair(self.tmp.name, "seed_fig14_interference")
        out = {}
        for f in ("L1", "L2"):
            start, step, pings = r[f]
            # The water column above the bed (30 m below the transducer): the strongest sample.
            ks = [k for k in range(len(pings[0])) if 1.0 <= start + k * step < 28.0]
            out[f] = [max(p[k] for k in ks) for p in pings]
        floor = max(out["L1"])
        hit = [m for m in out["L2"] if m > floor + WELL_ABOVE_DB]
        print("Fig. 14: L1 water-column max %.1f dB; L2 pings with a line above it + 20 dB: %d of %d"
              % (floor, len(hit), PINGS))
        # A pulse lands in the 1-28 m window (two-way 36 ms, plus its 1 ms) in 37 / 370 of the
        # pings: 6 of 60 expected (the interferer's times are fixed by its interval, phase and a
        # 2 ms jitter drawn from the seeded generator, so the count is reproducible); at least half.
        self.assertGreaterEqual(len(hit), 3)
        self.assertLess(len(hit), PINGS)  # lines, not a lifted picture

    def test_fig15_fish_and_reverberation(self):
        r = render_pair(self.tmp.name, "seed_fig15_fish_reverberation")
        # 7-16 m below the transducer: the layer (9-15 m deep) and the school (12-18 m deep).
        l1 = mean_db(*r["L1"], 7.0, 16.0)
        l2 = mean_db(*r["L2"], 7.0, 16.0)
        print("Fig. 15, 7-16 m: L1 %.1f dB, L2 %.1f dB" % (l1, l2))
        self.assertGreater(l2, l1 + WELL_ABOVE_DB)
        # The school stands out of the reverberation: its strongest samples well above the layer.
        start, step, pings = r["L2"]
        ks = [k for k in range(len(pings[0])) if 9.5 <= start + k * step < 15.5]
        peak = max(max(p[k] for k in ks) for p in pings)
        self.assertGreater(peak, -72.0 + 10.0)

    def test_figs_9_to_12_keep_their_bed_at_l2(self):
        # Figs. 9-12 are about the bed and the gain: their L2 rendition is the speckled bottom of
        # the scene's sediment (phenomena.default_sediment names it). The ship is stationary and
        # the speckle belongs to the place and the seed, so both beds carry the same speckle and
        # the difference is the bed's: rock's S_b stays high off the normal (-11.7 dB at 60 deg
        # grazing against clay's -27.5), so more of the footprint answers. Gain 9 draws
        # 3 steps x 3 dB = 9 dB above gain 6 (phenomena.gain_step_db).
        rock = render_pair(self.tmp.name, "seed_fig11_rock")["L2"]
        clay = render_pair(self.tmp.name, "seed_fig11_clay")["L2"]
        g5 = er.render_samples(self.tmp.name, "g6", None, PINGS, fidelity="L2", seed=3,
                               scene_path=os.path.join(er.SCENES, "seed_fig12_gain6.json"))
        g9 = er.render_samples(self.tmp.name, "g9", None, PINGS, fidelity="L2", seed=3,
                               scene_path=os.path.join(er.SCENES, "seed_fig12_gain9.json"))
        e_rock = mean_db(*rock, 29.0, 32.0)
        e_clay = mean_db(*clay, 29.0, 32.0)
        print("Figs. 9-12 at L2, bottom echo 29-32 m: rock %.1f dB, clay %.1f dB; gain 9 - gain 6 %.1f dB"
              % (e_rock, e_clay, mean_db(*g9, 29.0, 32.0) - mean_db(*g5, 29.0, 32.0)))
        self.assertGreater(e_rock, e_clay + 3.0)
        self.assertAlmostEqual(mean_db(*g9, 29.0, 32.0) - mean_db(*g5, 29.0, 32.0), 9.0, delta=0.5)


if __name__ == "__main__":
    unittest.main()
