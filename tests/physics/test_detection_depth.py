"""Detection a navigator can trust, through `echotwin render`: a bottom in IMO's range (2-200 m) on the
scales up to IMO's deep 200 m one gives the right depth within IMO's accuracy at 50 and 200 kHz, deeper
scales give a right depth or none; the gain acts as on a real sounder (too little and a deep, weak bottom
is lost, a shallow one is not). The no-depth side is test_detection_reach.py."""

import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_detection_reach import DRAFT_M, EXE, FREQS, detected, imo_tolerance_m, render, scene  # noqa: E402


class DetectionDepth(unittest.TestCase):
    def setUp(self):
        if not os.path.exists(EXE):
            print("skipped: %s is not built" % EXE)
            sys.exit(77)
        self.tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self.tmp.cleanup)

    def test_reachable_bottom_gives_the_right_depth(self):
        # IMO's depth range (2-200 m) on scales up to IMO's deep 200 m one: every ping after the first
        # (a fresh acquisition) gives a depth, each within IMO's accuracy of the geometric truth the
        # render reports (measured at the device's 1500 m/s, as the sounder measures). Deeper scales:
        # each depth reported is right (a bottom the sounder cannot reach gives none, not a wrong one).
        cases = [(5, 3.5), (10, 7.0), (20, 14.0), (50, 35.0), (100, 70.0), (200, 140.0), (500, 350.0), (800, 560.0)]
        for mode, f_hz in FREQS.items():
            for scale, depth in cases:
                rows = render(self.tmp.name, scene(depth + DRAFT_M, scale, mode), 8, "L2")
                got = detected(rows)
                if scale <= 200:
                    self.assertGreaterEqual(len(got), len(rows) - 1, "%d kHz, %g m over %g m: bottom lost" % (f_hz // 1000, scale, depth))
                for d, truth, conf in got:
                    self.assertLessEqual(abs(d - truth), imo_tolerance_m(truth, scale),
                                         "%d kHz, %g m scale: %.2f m against %.2f m" % (f_hz // 1000, scale, d, truth))
                    self.assertGreater(conf, 0.0)

    def test_too_little_gain_loses_a_deep_bottom_not_a_shallow_one(self):
        # The detector's threshold is on the displayed level (gain included), as a sounder's is. Over
        # clay (a weak bottom) at 50 kHz the bottom's TVG'd peak falls with depth (-15 dB at 14 m,
        # -24 dB at 350 m: once the pulse, not the beam, limits the insonified area the surface echo
        # falls about 10 log R after a 20 log R TVG, acoustics.md §1.6), so at gain 0 (3 dB per
        # step below gain 5: -15 dB) the 350 m bottom falls below the -35 dB threshold while the 14 m
        # one stays above it; gain 5 finds both. Noise is not the limit: both stand > 60 dB above it.
        deep = scene(350.0 + DRAFT_M, 500, "low")
        shallow = scene(14.0 + DRAFT_M, 20, "low")
        for sc in (deep, shallow):
            sc["phenomena"] = {"default_sediment": "clay"}
            del sc["charts"][0]["sediment"]
        self.assertGreaterEqual(len(detected(render(self.tmp.name, deep, 6, "L1"))), 5)
        self.assertGreaterEqual(len(detected(render(self.tmp.name, shallow, 6, "L1"))), 5)
        deep["device"]["gain"] = 0
        self.assertEqual(detected(render(self.tmp.name, deep, 6, "L1")), [])
        shallow["device"]["gain"] = 0
        self.assertGreaterEqual(len(detected(render(self.tmp.name, shallow, 6, "L1"))), 5)


if __name__ == "__main__":
    unittest.main()
