"""Detection a navigator can trust, through `echotwin render` (the product's own ping loop, device and
detector): a bottom the sounder cannot reach gives no depth at all, never a wrong one, at 50 and 200 kHz
on every range scale from 5 m to 10 km, at L2 (speckled noise) and L1 (mean noise). The depths it does
give are checked in test_detection_depth.py."""

import csv
import json
import os
import subprocess
import sys
import tempfile
import unittest

BIN = os.environ.get("ECHOTWIN_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "build", "release", "bin"))
EXE = os.path.join(BIN, "echotwin")

SCALES_M = [5, 10, 20, 50, 100, 200, 500, 800, 1000, 2000, 4000, 10000]
DRAFT_M = 2.5
FREQS = {"low": 50000, "high": 200000}


def imo_tolerance_m(depth_m, scale_m):
    """IMO MSC.74(69) Annex 4: +-0.5 m on the 20 m scale or +-5 m on the 200 m scale, or +-2.5 % of the
    indicated depth, whichever is greater (../shared/reference/nmea-interfaces.md §1.5). Both fixed
    parts are 2.5 % of their scale; other scales get 2.5 % of theirs (our reading for the scales IMO
    does not name)."""
    return max(0.025 * scale_m, 0.025 * depth_m)


def scene(depth_m, scale_m, mode, gain=5):
    return {"schema": "echotwin.scene/1", "name": "reach %g m on %g m" % (depth_m, scale_m),
            "transducer": {"draft_m": DRAFT_M, "frequencies_hz": [50000, 200000]},
            "charts": [{"kind": "route_depths", "sediment": "medium-sand", "corridor_half_width_m": 5000,
                        "points": [[50.1, -10.12, depth_m], [50.1, -10.08, depth_m]]}],
            "device": {"range_m": scale_m, "range_scales_m": [scale_m], "gain": gain, "frequency_mode": mode},
            "route": {"speed_kn": 8.0, "loop": False, "waypoints": [[50.1, -10.11], [50.1, -10.09]]}}


def render(tmp, sc, pings, fidelity):
    path = os.path.join(tmp, "scene.json")
    with open(path, "w") as f:
        json.dump(sc, f)
    out_csv = os.path.join(tmp, "out.csv")
    r = subprocess.run([EXE, "render", "--scene", path, "--pings", str(pings), "--fidelity", fidelity,
                        "--png", os.path.join(tmp, "out.png"), "--csv", out_csv],
                       capture_output=True, text=True, timeout=60)
    if r.returncode != 0:
        raise AssertionError("render failed (%d): %s" % (r.returncode, r.stderr))
    with open(out_csv) as f:
        return list(csv.DictReader(f))


def detected(rows):
    return [(float(r["detected_depth_below_transducer_m"]), float(r["true_depth_below_transducer_m"] or "nan"),
             float(r["confidence"])) for r in rows if r["detected_depth_below_transducer_m"]]


class DetectionReach(unittest.TestCase):
    def setUp(self):
        if not os.path.exists(EXE):
            print("skipped: %s is not built" % EXE)
            sys.exit(77)
        self.tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self.tmp.cleanup)

    def test_out_of_reach_bottom_gives_no_depth(self):
        # Beyond the range scale (3000 m of water under every scale up to 2 km), or inside it but out of
        # the sounder's reach: 200 kHz loses 2 alpha R = 324 dB to absorption over 3000 m (54 dB/km,
        # acoustics.md §1.3), 50 kHz 270 dB over 9000 m (15 dB/km), far more than a ~220 dB source
        # level can give. Either way the TVG-lifted noise fills the late samples, and none of it may
        # be reported as the bottom.
        # At gain 9 (+12 dB) the held noise lies above the display threshold, so only the
        # noise-relative criterion keeps it out. L2 (speckled noise, the harder case) on every
        # scale; L1 (the mean noise) on IMO's scales and the deep ones.
        for fidelity, pings, scales in (("L2", 12, SCALES_M), ("L1", 2, [20, 200, 800, 2000, 4000, 10000])):
            gain = 9
            for mode, f_hz in FREQS.items():
                for scale in scales:
                    depth = 3000.0 if (scale < 3000 or f_hz == 200000) else 9000.0
                    rows = render(self.tmp.name, scene(depth, scale, mode, gain), pings, fidelity)
                    self.assertEqual(len(rows), pings)
                    self.assertEqual(detected(rows), [],
                                     "%s gain %d %d kHz, %g m scale over %g m: a depth was reported" % (fidelity, gain, f_hz // 1000, scale, depth))


if __name__ == "__main__":
    unittest.main()
