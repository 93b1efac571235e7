"""Every catalogue sediment's bottom echo at L1, through `echotwin render`, against the Jackson beam
integral (seabed_integral.py), at 50 kHz and 200 kHz.

The ship sails a flat 30 m seabed (below the transducer) laid out as one zone per catalogue sediment
(the builtin chart's `sediment_zones`); each ping's echo is drawn from the sediment under the
transducer, which render's CSV names (the table the engine used). Per sediment the echo's S_a (the
displayed Sv integrated over [P - 3 m, 1.3 P], gain 5 = no gain) must equal the integral's.

Tolerance (0.15 dB), from what the two sides compute differently, each bounded before running:
  - the engine's Jackson table against the exact model: <= 0.05 dB (docs/model.md §4, its budget);
  - its range kernel, constant over nodes h <= min(L/4, half a sample cell, half the relief's rms)
    apart with the kernel's jump at P on a node boundary: the midpoint rule's relative error
    (h/w)^2/24 for a kernel varying on a scale w; the narrowest here is the two-way beam's fall to
    -6 dB at its half width, P (1 - cos 6 deg) / ln 4 = 0.12 m at 30 m, against h = 0.025 m: 0.2 %,
    0.01 dB; its 0.05 deg incidence grid for sigma_b and the beam, linearly interpolated, against
    angular features >= 1 deg wide: (0.05/1)^2 / 8 = 3e-4, nothing;
  - absorption left over inside a pulse, 2 alpha L <= 2 x 0.05 dB/m x 0.225 m = 0.02 dB (200 kHz);
  - the r^2 weighting under the rise/receiver/relief smoothings, (s/P)^2 < 1e-4; the side lobes past
    the engine's kernel end (3 beam widths + 2 deg = 38 deg, the window 39.7 deg) at the -60 dB
    floor: < 0.001 dB;
  - samples printed to 0.01 dB (rounding +-0.005 dB);
  - the noise over the window, checked below to be under 1 % of the echo: <= 0.04 dB.
  Sum: 0.125 dB, so 0.15 dB. (A jump inside a node, as the engine had with the seabed relief on,
  put rock 0.28 dB low: docs/model.md "The charts' seabed in the echo".)

And the sediments must be told apart: the spread of S_a over the catalogue is many times the
tolerance (a sediment drawn as the default would sit on medium sand's value and fail).
"""

import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import seabed_integral as si  # noqa: E402

TOL_DB = 0.15
P_M = 30.0          # chart 32.5 m, draft 2.5 m
WINDOW = (3.0, 1.3)  # [P - 3 m, 1.3 P]: the whole echo, short of the second echo at 2 P + draft
THETA_MAX_DEG = math.degrees(math.acos(1 / 1.3))


class SeabedLevelL1(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        si.require_binaries("echotwin")
        cls.sediments = si.catalogue()
        cls.tmp = tempfile.mkdtemp(prefix="echotwin-l1-")

    def check_frequency(self, frequency_hz):
        # 20 m zones at 10 kn, 2 pings/s: 2.6 m per ping, 7-8 pings per sediment.
        zone_m = 20.0
        scene = si.zones_scene(self.sediments, zone_m, 10.0, 2.0, "L1", frequency_hz=frequency_hz)
        pings = int(zone_m * len(self.sediments) / (10 * 1852 / 3600) * 2) + 4
        rows, samples = si.render(scene, pings, "L1", tmp=self.tmp)
        per = si.echo_sa_by_sediment(rows, samples, P_M, WINDOW)
        self.assertEqual(sorted(per), sorted(self.sediments), "every sediment's zone drew its own echo")
        # Noise is negligible over the window: the same width before the echo holds < 1 % of it.
        start, step, db = samples[len(samples) // 2]
        noise = si.integrate_sv(start, step, db, P_M - 3.0 - 0.3 * P_M - 3.0, P_M - 3.0)
        beam = si.Beam(12.0)
        c = 1500.0
        pulse_m = c * si.PULSE_50M_SCALE_S / 2
        got, want = {}, {}
        for s in self.sediments:
            vals = per[s]
            # L1 is the mean envelope: every ping over one flat sediment is the same.
            self.assertLess(max(vals) / min(vals) - 1, 1e-3, s)
            got[s] = 10 * math.log10(vals[0])
            self.assertLess(noise, 0.01 * vals[0], s)
            want[s] = si.sa_db(beam, si.sigma_b_table(s, frequency_hz, c), P_M, pulse_m, THETA_MAX_DEG)
        bad = {s: (round(got[s], 2), round(want[s], 2)) for s in self.sediments if abs(got[s] - want[s]) > TOL_DB}
        self.assertFalse(bad, "S_a (render, integral) dB off by more than %.2f dB at %g kHz" % (TOL_DB, frequency_hz / 1e3))
        spread = max(want.values()) - min(want.values())
        self.assertGreater(spread, 20 * TOL_DB)
        print("%g kHz: %d sediments, S_a %.1f..%.1f dB, worst |render - integral| %.3f dB" % (
            frequency_hz / 1e3, len(got), min(got.values()), max(got.values()),
            max(abs(got[s] - want[s]) for s in got)))

    def test_50_khz(self):
        self.check_frequency(50000.0)

    def test_200_khz(self):
        self.check_frequency(200000.0)


if __name__ == "__main__":
    unittest.main()
