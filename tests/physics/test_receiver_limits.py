"""A receiver with limits, through `echotwin render --samples` (the product's device, engine and
receiver): no displayed sample exceeds the receiver's documented ceiling on any range scale at any
frequency from 1 kHz to 1 MHz, and the picture never goes blank (the TVG is held at its range instead of
overflowing); the TVG acts alike on every contribution (bottom, noise, a scattering layer, surface
bubbles, another sounder's pulse), so switching it off lowers every sample by the same law."""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

BIN = os.environ.get("ECHOTWIN_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "build", "release", "bin"))
EXE = os.path.join(BIN, "echotwin")

CEILING_DB = 20.0  # ReceiverConfig::ceiling_db's default (core/echo/echo_config.hpp, docs/model.md "Receiver")


def scene(f_hz, scale_m, depth_m, gain=5, tvg=True, phenomena=None, samples=1000):
    s = {"schema": "echotwin.scene/1", "name": "receiver %g Hz on %g m" % (f_hz, scale_m),
         "transducer": {"draft_m": 2.5, "frequencies_hz": [f_hz]},
         "charts": [{"kind": "route_depths", "sediment": "rock", "corridor_half_width_m": 5000,
                     "points": [[50.1, -10.12, depth_m], [50.1, -10.08, depth_m]]}],
         "device": {"range_m": scale_m, "range_scales_m": [scale_m], "gain": gain, "tvg": tvg,
                    "samples_per_ping": samples},
         "route": {"speed_kn": 0.0, "loop": False, "waypoints": [[50.1, -10.11], [50.1, -10.09]]}}
    if phenomena:
        s["phenomena"] = phenomena
    return s


def render_samples(tmp, sc, pings, fidelity, tag="s"):
    path = os.path.join(tmp, tag + ".json")
    with open(path, "w") as f:
        json.dump(sc, f)
    out = os.path.join(tmp, tag + ".samples")
    r = subprocess.run([EXE, "render", "--scene", path, "--pings", str(pings), "--fidelity", fidelity,
                        "--png", os.path.join(tmp, tag + ".png"), "--samples", out],
                       capture_output=True, text=True, timeout=60)
    if r.returncode != 0:
        raise AssertionError("render failed (%d): %s" % (r.returncode, r.stderr))
    rows = []
    with open(out) as f:
        for line in f:
            v = line.strip().split(",")
            rows.append((float(v[1]), float(v[2]), [float(x) for x in v[3:]]))
    return rows


class ReceiverLimits(unittest.TestCase):
    def setUp(self):
        if not os.path.exists(EXE):
            print("skipped: %s is not built" % EXE)
            sys.exit(77)
        self.tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self.tmp.cleanup)

    def test_no_sample_above_the_ceiling_and_never_blank(self):
        # Over rock at 30 m (the strongest bottom in the catalogue) at gain 9 (+12 dB), from 1 kHz to
        # 1 MHz (1, 50, 200 kHz and 1 MHz) on range scales from 5 m to 10 km: the uncapped 20 log R +
        # 2 alpha R law reaches 80 dB + 2 x 15 dB/km x 10 km = 380 dB at 50 kHz and thousands of dB
        # at 1 MHz. The samples must stay at or below the ceiling (the file rounds to 0.01 dB), and
        # the far half of each ping must not fall to the display floor (-200 dB) as an overflowed
        # product does: the noise after the held TVG is still there.
        for f_hz in (1000, 50000, 200000, 1000000):
            for scale in (5, 50, 800, 10000):
                rows = render_samples(self.tmp.name, scene(f_hz, scale, 32.5, gain=9), 1, "L1")
                for start, step, s in rows:
                    self.assertLessEqual(max(s), CEILING_DB + 0.005, "%g Hz on %g m" % (f_hz, scale))
                    far = s[len(s) // 2:]
                    self.assertGreater(min(far), -150.0, "%g Hz on %g m: the far half went blank" % (f_hz, scale))
                    self.assertTrue(all(math.isfinite(x) for x in s))

    def test_a_scene_ceiling_holds(self):
        # The ceiling is the scene's (phenomena.receiver.ceiling_db): a low one clips the bottom echo.
        rows = render_samples(self.tmp.name, scene(50000, 50, 32.5, gain=9, phenomena={"receiver": {"ceiling_db": -20}}), 2, "L1")
        for _, _, s in rows:
            self.assertLessEqual(max(s), -20.0 + 0.005)
            self.assertGreaterEqual(sum(1 for x in s if x >= -20.005), 2)  # the bottom reaches it

    def test_tvg_off_lowers_every_contribution_alike(self):
        # L2 with a scattering layer, surface bubbles and another sounder's pulses on the 200 m scale
        # at 50 kHz. The same seed draws the same speckle and noise with TVG on and off, so every
        # sample's difference must be the one TVG law 20 log R + 2 alpha R (R the sample's device
        # range, at least 0.5 m), whatever contribution the sample holds: fit 2 alpha on the
        # noise-only stretch below the bottom and require every other sample to follow it. Tolerance:
        # the samples file rounds to 0.01 dB (+-0.005 per sample, +-0.01 on a difference), 0.02 dB
        # leaves room for the float samples. The layer, the bubbles and the pulses each add more
        # than 20 dB at their ranges (checked), so a contribution that kept its TVG would be 40 dB off.
        ph = {"layers": [{"depth_m": 60, "thickness_m": 10, "sv_db": -50}],
              "bubbles": {"surface_sv_db": -40},
              "interference": {"interval_s": 0.07, "level_db": 0, "pulse_length_s": 0.002},
              "speckle": {}}
        on = render_samples(self.tmp.name, scene(50000, 200, 150.0, tvg=True, phenomena=ph), 3, "L2", "on")
        off = render_samples(self.tmp.name, scene(50000, 200, 150.0, tvg=False, phenomena=ph), 3, "L2", "off")
        plain = render_samples(self.tmp.name, scene(50000, 200, 150.0, tvg=True), 3, "L2", "plain")
        for (start, step, s_on), (_, _, s_off), (_, _, s_plain) in zip(on, off, plain):
            r = [max(0.5, start + i * step) for i in range(len(s_on))]
            d = [a - b for a, b in zip(s_on, s_off)]
            spread = [di - 20.0 * math.log10(ri) for di, ri in zip(d, r)]
            # 2 alpha from the samples between 175 and 200 m (past the bottom's echo and tail).
            idx = [i for i, ri in enumerate(r) if ri > 175.0]
            two_alpha = sum(spread[i] for i in idx) / sum(r[i] for i in idx)
            self.assertGreater(two_alpha, 0.005)  # 50 kHz absorbs ~15 dB/km: 2 alpha ~ 0.03 dB/m
            self.assertLess(two_alpha, 0.06)
            clutter = [i for i in range(len(s_on)) if s_on[i] - s_plain[i] > 20.0]
            self.assertGreater(len(clutter), 20)  # the layer, bubbles and pulses are there
            for i in range(len(s_on)):
                if s_on[i] >= CEILING_DB - 0.01 or s_off[i] <= -199.0:
                    continue  # clipped at the ceiling or at the display floor: no law to see
                self.assertAlmostEqual(spread[i], two_alpha * r[i], delta=0.02,
                                       msg="sample %d at %.1f m: TVG on - off = %.2f dB" % (i, r[i], d[i]))


if __name__ == "__main__":
    unittest.main()
