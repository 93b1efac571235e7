"""Speckle statistics of the bottom echo through `echotwin render` at L2 and L3.

Fully developed speckle has an exponential intensity about the mean echo, whatever the echo's
shape, so 10 log10 of it has the standard deviation (10 / ln 10) pi / sqrt 6 = 5.57 dB (log of an
exponential variate: the Gumbel law, variance pi^2 / 6, excess kurtosis 12 / 5). The test pools,
over the samples where the mean echo lies within 20 dB of its peak, each sample's dB about that
sample's mean over the pings, the ship moving far enough per ping (17 m; the footprint is 3.2 m
across) that every ping sees new seabed.

Tolerance: three standard errors of a sample standard deviation of N independent values,
sigma sqrt((kurtosis - 1) / (4 N)) = 5.57 dB * 1.049 / sqrt(N), with N counted conservatively as
pings times the window's length in pulse lengths (samples closer than a pulse are correlated).
L3 used to smooth |field|^2 and gave 2.8-4.1 dB. The K-distribution's mean is checked on a layer.
"""

import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echo_render as er  # noqa: E402

RAYLEIGH_STD_DB = 10 / math.log(10) * math.pi / math.sqrt(6)   # 5.57 dB
H_M = 15.0
DRAFT_M = 2.5
PULSE_M = 0.3e-3 * 1500 / 2     # the device's 0.3 ms pulse on the 50 m scale (rise adds ~7 cm)


def scene(fidelity, phenomena=None):
    # 2000 samples on the 50 m scale: 2.5 cm cells, a ninth of the pulse, so a cell's average of
    # the intensity hardly smooths the speckle (L3 samples |envelope|^2 averaged over its cell).
    return er.flat_scene(H_M + DRAFT_M, "medium-sand", fidelity=fidelity, phenomena=phenomena, speed_kn=20.0,
                         ping_rate_hz=0.6, samples=2000, water={"wind_speed_mps": 2.0})


def echo_window(start, step, pings, within_db=20.0):
    n = len(pings[0])
    mean = [sum(er.lin(p[k]) for p in pings) / len(pings) for k in range(n)]
    lo = int((H_M - 2.0 - start) / step)
    hi = int((H_M + 6.0 - start) / step)
    peak = max(mean[lo:hi])
    return [k for k in range(lo, hi) if mean[k] >= peak / er.lin(within_db)], mean


def pooled_std_db(pings, window):
    n = len(pings)
    ss = 0.0
    for k in window:
        m = sum(p[k] for p in pings) / n
        ss += sum((p[k] - m) ** 2 for p in pings)
    return math.sqrt(ss / (len(window) * (n - 1)))


def independent(pings, window, step):
    return len(pings) * max(1, int(len(window) * step / (PULSE_M + 0.07)))


class Speckle(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        er.require_binary()
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def check_rayleigh(self, fidelity, pings, phenomena=None):
        start, step, p = er.render_samples(self.tmp.name, fidelity, scene(fidelity, phenomena), pings)
        window, _ = echo_window(start, step, p)
        got = pooled_std_db(p, window)
        n = independent(p, window, step)
        tol = 3 * RAYLEIGH_STD_DB * math.sqrt((5.4 - 1) / 4) / math.sqrt(n)
        print("%s: std of the echo's dB over %d pings, %d samples: %.2f dB (Rayleigh %.2f +- %.2f)"
              % (fidelity, len(p), len(window), got, RAYLEIGH_STD_DB, tol))
        self.assertGreaterEqual(len(window), 3)
        self.assertAlmostEqual(got, RAYLEIGH_STD_DB, delta=tol)

    def test_l2_rayleigh_speckle_is_fully_developed(self):
        self.check_rayleigh("L2", 300, {"speckle": {}})

    def test_l3_coherent_sum_is_fully_developed(self):
        self.check_rayleigh("L3", 200)

    def test_k_distributed_speckle_keeps_the_mean_level(self):
        # K speckle is exponential speckle times a Gamma(nu, 1/nu) texture of mean 1, so a layer of
        # Sv -45 dB (15-35 m, the bed at 45 m below the surface) still shows -45 dB on average for
        # every nu. Relative standard error of the mean over N independent texture nodes (one per
        # pulse length along the beam, new ones each ping as the ship moves 17 m): the intensity's
        # relative variance is 2 (1 + 1/nu) - 1, so SE = sqrt((1 + 2/nu) / N), N = 71 nodes in the
        # 17-33 m interior times the pings. The former Wilson-Hilferty texture lost 3.3 dB at
        # nu = 0.05 and 1.2 dB at nu = 0.1.
        sv_db = -45.0
        for nu in (0.05, 0.1, 1.0):
            with self.subTest(nu=nu):
                ph = {"speckle": {"k_distributed": True, "k_shape": nu},
                      "layers": [{"depth_m": 25.0, "thickness_m": 20.0, "sv_db": sv_db}]}
                sc = er.flat_scene(45.0, "medium-sand", fidelity="L2", phenomena=ph, speed_kn=20.0, ping_rate_hz=0.6,
                                   samples=400, water={"wind_speed_mps": 2.0})
                start, step, p = er.render_samples(self.tmp.name, "k%g" % nu, sc, 150)
                # Samples are ranges below the transducer (2.5 m below the surface).
                window = [k for k in range(len(p[0])) if 17.0 - DRAFT_M <= start + k * step <= 33.0 - DRAFT_M]
                got = sum(er.lin(q[k]) for q in p for k in window) / (len(p) * len(window))
                n = len(p) * int((33.0 - 17.0) / PULSE_M)
                se = math.sqrt((1 + 2 / nu) / n)
                diff_db = 10 * math.log10(got / er.lin(sv_db))
                tol_db = 10 * math.log10(1 + 3 * se)
                print("K nu=%g: mean level of the layer over %d pings: %+.2f dB re its Sv (tolerance %.2f dB)"
                      % (nu, len(p), diff_db, tol_db))
                self.assertLess(abs(diff_db), tol_db)


if __name__ == "__main__":
    unittest.main()
