"""Earlier transmissions' multiples and water column in the next receive window, through `echotwin
render --samples` (docs/model.md "Second-trace echoes").

On the 200 m scale at 2 pings/s the interval is T = 0.5 s and the device staggers it by s = 0.05 s
(odd pings leave s after their tick), so the time S since the previous transmission alternates
T + s = 0.55 s on odd pings and T - s = 0.45 s on even ones: an echo from true range R of the
previous transmission is drawn at R - c S / 2, R - 412.5 m on odd pings and R - 337.5 m on even
ones, at the level of its true range under the TVG of the range it is drawn at, i.e.
20 log(R / r) + 2 alpha (R - r) below what it shows at R (r = R - c S / 2).

- The second bottom (the image law's first multiple). Rock 247.5 m below the transducer (draft
  2.5 m): the bottom lies beyond the scale and its own echo reaches no window (247.5 m is before
  this window's 337.5 m offset), but its multiple at R_2 = 2 x 247.5 + 2.5 = 497.5 m returns after
  the next transmission: a false echo at 85.0 m on odd pings and 160.0 m on even ones, none on the
  first ping. Its samples equal those of a window shifted by 412.5 m (drawing the multiple at its
  true range, where no earlier transmission reaches: T = 0.867 s there) less the TVG difference.
- The water column: a scattering layer (Sv -55 dB, depths 390-410 m) over 3000 m of water: on even
  pings it is drawn at 50-70 m (397.5 m below the transducer less 337.5 m), on odd ones nowhere
  (it would lie at -15 m); its samples equal those of a window shifted by 337.5 m less the TVG
  difference. L2 without speckle, so the samples are the mean (no random draw).
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import echo_render as er  # noqa: E402
from test_second_trace import francois_garrison_db_per_m  # noqa: E402

DRAFT_M = 2.5
C = 1500.0
T_S, STAGGER_S = 0.5, 0.05
D_ODD_M, D_EVEN_M = C * (T_S + STAGGER_S) / 2, C * (T_S - STAGGER_S) / 2  # 412.5, 337.5
RANGE_M, SAMPLES = 200.0, 1000  # 0.2 m samples
PULSE_M = C * 1.0e-3 / 2        # the 200 m scale's 1 ms pulse


def scene(depth_m, sediment, fidelity, shift_m=0.0, phenomena=None, stagger=None):
    s = er.flat_scene(depth_m, sediment, fidelity=fidelity, draft_m=DRAFT_M, frequency_hz=50000, beam_width_deg=12.0,
                      range_m=RANGE_M, samples=SAMPLES, ping_rate_hz=2.0, phenomena=phenomena)
    s["device"]["gain"] = 9
    if shift_m:
        s["device"]["shift_m"] = shift_m
    if stagger is not None:
        s["device"]["ping_stagger_fraction"] = stagger
    return s


def render(tmp, tag, sc, pings):
    """(range_start_m, step_m, [samples per ping]) from `echotwin render --samples`."""
    return er.render_samples(tmp, tag, sc, pings)


def onset(samples, start, step):
    """Range of the first sample within 20 dB of the ping's strongest, when that stands 30 dB over
    the ping's median (its noise); else None."""
    top = max(samples)
    if top < sorted(samples)[len(samples) // 2] + 30.0:
        return None
    for k, v in enumerate(samples):
        if v >= top - 20.0:
            return start + k * step


def tvg_difference_db(r_m, d_m, alpha_db_per_m):
    """How much weaker an echo from true range r + d displays when drawn at r: 20 log((r + d) / r)
    + 2 alpha d (the TVG of r instead of r + d; both TVGs inside their 120 dB range here)."""
    return 20.0 * math.log10((r_m + d_m) / r_m) + 2.0 * alpha_db_per_m * d_m


class EarlierEchoes(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        er.require_binary()
        cls.tmp = tempfile.mkdtemp(prefix="echotwin-second-trace-echoes-")
        cls.alpha = francois_garrison_db_per_m(50000)

    def compare(self, a, noise_a, b, noise_b, d_m, start, step, lo_m, hi_m):
        """Samples k of ping a (drawn at r) against sample k of b (a window shifted by d: drawn at
        r + d, its true range): a - b = -tvg_difference_db(r, d) where both stand 30 dB over their
        noise (its share of a sample then under 10 log(1 + 10^-3) = 0.004 dB). Tolerance: the print
        rounding of both samples (0.005 dB each) and the noise's share of each: 0.02 dB, 0.03 taken."""
        compared = 0
        for k in range(len(a)):
            r = start + k * step
            if not lo_m <= r <= hi_m or a[k] - noise_a[k] < 30.0 or b[k] - noise_b < 30.0:
                continue
            self.assertAlmostEqual(a[k] - b[k], -tvg_difference_db(r, d_m, self.alpha), delta=0.03, msg=(k, r))
            compared += 1
        return compared

    def test_previous_pings_second_bottom(self):
        p_m = 247.5
        r2 = 2 * p_m + DRAFT_M  # the first multiple's range (image law, acoustics.md §1.8)
        start, step, pings = render(self.tmp, "multiple", scene(p_m + DRAFT_M, "rock", "L1"), 7)
        self.assertIsNone(onset(pings[0], start, step), "an echo on the first ping (no earlier transmission)")
        for k in range(1, len(pings)):
            expected = r2 - (D_ODD_M if k % 2 else D_EVEN_M)  # 85.0 m odd, 160.0 m even
            edge = onset(pings[k], start, step)
            self.assertIsNotNone(edge, "no second bottom of the previous ping on ping %d" % k)
            # As the first trace's onset (test_second_trace.py): at most a sample after the image
            # plane's range, at most 1 m ahead of it (the rock's relief, rms 0.30 m under the
            # 52 m footprint of the 247.5 m plane, brings the 1 % point about 1.6 h forward).
            self.assertGreater(edge, expected - 1.0 - step, (k, edge, expected))
            self.assertLess(edge, expected + step, (k, edge, expected))
        # Its level: the same multiple drawn at its true range by a window shifted by 412.5 m.
        start_b, step_b, pings_b = render(self.tmp, "multiple_true", scene(p_m + DRAFT_M, "rock", "L1", shift_m=D_ODD_M), 3)
        self.assertAlmostEqual(start_b, start + D_ODD_M, places=3)
        b = pings_b[1]
        # B's noise: the samples 20-40 m before the multiple (457.5-477.5 m), raised by the TVG'd
        # noise's rise to 500 m (20 log(500/457.5) + 2 alpha 42.5 m = 1.8 dB; 2 dB taken).
        noise_b = max(b[k] for k in range(len(b)) if 457.5 <= start_b + k * step_b < 477.5) + 2.0
        n = self.compare(pings[1], pings[0], b, noise_b, D_ODD_M, start, step, 85.0 - 1.0, 85.0 + 2 * PULSE_M)
        self.assertGreaterEqual(n, 3, "the false second bottom is not 30 dB over the noise anywhere")

    def test_previous_pings_scattering_layer(self):
        layer = {"depth_m": 400.0, "thickness_m": 20.0, "sv_db": -55.0}
        ph = {"layers": [layer]}
        start, step, pings = render(self.tmp, "layer", scene(3000.0, "medium-sand", "L2", phenomena=ph), 6)
        top, bottom = 390.0 - DRAFT_M - D_EVEN_M, 410.0 - DRAFT_M - D_EVEN_M  # 50 and 70 m
        noise = pings[0]  # no earlier transmission: the mean noise alone
        for k in range(1, len(pings)):
            inside = [pings[k][i] - noise[i] for i in range(len(noise)) if top + PULSE_M < start + i * step < bottom - step]
            if k % 2:
                # Odd pings: the previous transmission's layer lies before this window opens.
                self.assertLess(max(pings[k][i] - noise[i] for i in range(len(noise))), 0.01, "an echo on odd ping %d" % k)
            else:
                self.assertGreater(min(inside), 30.0, "no layer of the previous ping at 50-70 m on ping %d" % k)
        start_b, step_b, pings_b = render(self.tmp, "layer_true", scene(3000.0, "medium-sand", "L2", shift_m=D_EVEN_M,
                                                                         phenomena=ph), 3)
        self.assertAlmostEqual(start_b, start + D_EVEN_M, places=3)
        b = pings_b[1]
        # B's noise: the samples 20-40 m before the layer (347.5-367.5 m) raised by the TVG'd noise's
        # rise to 410 m (20 log(410/347.5) + 2 alpha 62.5 m = 2.9 dB; 3 dB taken).
        noise_b = max(b[k] for k in range(len(b)) if 347.5 <= start_b + k * step_b < 367.5) + 3.0
        n = self.compare(pings[2], noise, b, noise_b, D_EVEN_M, start, step, top, bottom + PULSE_M)
        self.assertGreaterEqual(n, 50, "the previous ping's layer is not 30 dB over the noise")


if __name__ == "__main__":
    unittest.main()
