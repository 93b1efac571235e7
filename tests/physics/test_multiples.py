"""Bottom multiples through `echotwin render` (L1) against the image law with the bed's roughness
(docs/model.md "Multiples"), re-derived here from the model's inputs, not from the engine's code.

The quantity is the second echo's TVG'd energy over the first's, both summed over their whole
extent (sum of 10^(Sv/10) times the sample step): for echoes of the same bed and beam this ratio
does not depend on the pulse or the echo's shape, where a peak ratio would.

Law (docs/model.md "Multiples"): the path down H, up and down H + z_t (surface), up H, unfolded
into a straight line; each reflection sends energy |R|^2 exp(-(2kh)^2) specularly and the rest of
its |R|^2 over a Gaussian lobe of rms deflection 2s per component; transmit and receive patterns are
Gaussians of rms beta per component with pi beta^2 = psi, the piston's equivalent beam angle. The
seabed's lobe is the one whose Kirchhoff backscatter is the sediment's S_b at normal incidence,
sigma_b(0) = E_d / (8 pi s^2); its relief h from the Jackson roughness spectrum over the -3 dB
footprint; the sea surface's h from Pierson-Moskowitz and s from Cox & Munk.
"""

import itertools
import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echo_render as er  # noqa: E402

FREQ_HZ = 50000.0
C_MPS = 1500.0
K = 2 * math.pi * FREQ_HZ / C_MPS
BEAM_DEG = 12.0
DRAFT_M = 2.5
H_M = 15.0                 # below the transducer, as in the measurement
RS = 0.95                  # phenomena.multiples.surface_reflection default


def relief_rms_m(gamma, w2_cm4, d_m):
    """RMS height of the Jackson spectrum W(K) = w2 (h0 K)^-gamma (h0 = 1 cm, K in rad/cm) at
    wavenumbers above 2 pi / d: h^2 = 2 pi w2 K0^(2 - gamma) / (gamma - 2)."""
    k0 = 2 * math.pi / (d_m * 100.0)
    return min(1.0, math.sqrt(2 * math.pi * w2_cm4 * k0 ** (2 - gamma) / (gamma - 2)) / 100.0)


def r90(rho, nu, delta):
    """|R| at normal incidence of a fluid half-space with complex sound-speed ratio nu (1 + i delta)
    re water: R = (rho - kappa) / (rho + kappa), kappa = (1 + i delta) / nu (APL-UW TR 9407)."""
    kappa = complex(1.0, delta) / nu
    return abs((rho - kappa) / (rho + kappa))


def received(lengths, reflections, beta):
    """Sum over each reflection's coherent / diffuse choice of prod(energy) * G^2, with G the
    Gaussian integral of the unfolded path (docs/model.md "Multiples")."""
    total = sum(lengths)
    rem = [sum(lengths[i + 1:]) for i in range(len(reflections))]
    out = 0.0
    for combo in itertools.product(*[((c, 0.0), (d, s)) for (c, d, s) in reflections]):
        energy = math.prod(e for e, _ in combo)
        if energy <= 0:
            continue
        c11 = beta ** 2 + sum(s * s for _, s in combo)
        c22 = total ** 2 * beta ** 2 + sum(r * r * s * s for r, (_, s) in zip(rem, combo))
        c12 = total * beta ** 2 + sum(r * s * s for r, (_, s) in zip(rem, combo))
        g2 = 1.0 / (c22 / beta ** 2 + (c11 * c22 - c12 ** 2) / beta ** 4)
        out += energy * g2
    return out


def law_db(sediment, wind_mps, psi_sr):
    row = er.sediment_row(sediment)["params"]
    r = r90(row["rho"], row["nu"], row["delta"])
    d = 2 * H_M * math.tan(math.radians(BEAM_DEG / 2))
    h = relief_rms_m(row["gamma"], row["w2_cm4"], d)
    coh = math.exp(-(2 * K * h) ** 2)
    sig0 = er.lin(er.sb_db(sediment, FREQ_HZ, 90.0))
    e_d = r * r * (1 - coh)
    s = min(0.5, max(0.005, math.sqrt(e_d / (8 * math.pi * sig0)))) if e_d > 0 else 0.005
    bed = (r * r * coh, e_d, 2 * s)
    hw = 0.25 * 0.21 * wind_mps ** 2 / 9.81
    coh_s = math.exp(-(2 * K * hw) ** 2)
    sea = (RS * RS * coh_s, RS * RS * (1 - coh_s), 2 * math.sqrt(0.5 * (0.003 + 5.12e-3 * wind_mps)))
    beta = math.sqrt(psi_sr / math.pi)
    first = received([H_M, H_M], [bed], beta) * H_M ** 2
    r2 = 2 * H_M + DRAFT_M
    second = received([H_M, H_M + DRAFT_M, H_M + DRAFT_M, H_M], [bed, sea, bed], beta) * r2 ** 2
    return 10 * math.log10(second / first), 20 * math.log10(r * RS)


def measured_db(tmp, tag, sediment, wind_mps, phenomena=None):
    ph = {"multiples": {"count": 2}}
    ph.update(phenomena or {})
    scene = er.flat_scene(H_M + DRAFT_M, sediment, fidelity="L1", phenomena=ph, water={"wind_speed_mps": wind_mps},
                          draft_m=DRAFT_M, frequency_hz=int(FREQ_HZ), beam_width_deg=BEAM_DEG, range_m=50)
    start, step, pings = er.render_samples(tmp, tag, scene, 2)
    db = pings[-1]
    r2 = 2 * H_M + DRAFT_M
    split = 0.5 * (H_M + r2)
    # The first echo from 1 m above the bed (relief, rise) to the midpoint; the second from there
    # to where the image plane's echo ends (the engine sums the bed out to 3 beam widths + 2 deg
    # off the normal: 38 deg, P / cos 38 = 41.2 m), short of the third echo (drawn: none).
    def energy(lo, hi):
        return sum(er.lin(v) for k, v in enumerate(db) if lo <= start + k * step < hi) * step
    e1 = energy(H_M - 1.0, split)
    e2 = energy(split, r2 / math.cos(math.radians(3 * BEAM_DEG + 2)) + 1.0)
    return 10 * math.log10(e2 / e1)


class Multiples(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        er.require_binary()
        cls.psi = er.piston_psi_sr(BEAM_DEG)
        cls.tmp = tempfile.TemporaryDirectory()

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    # Tolerance 0.3 dB: the law is exact for the engine's energies but for (i) the TVG'd energy of
    # a plane's echo being independent of its range only to first order in L / P (L = c tau / 2
    # plus the rise, ~0.3 m: 2 % at 15 m, 1 % at 32.5 m, so ~0.04 dB on the ratio), and (ii) the
    # windows, which hold each echo's whole extent (the sidelobe tails beyond are below -60 dB of
    # the peak, the engine's two-way floor, over a few metres: < 0.05 dB). 0.3 dB leaves room for
    # both and stays well below the effects checked: the old law's +1.7 to +3 dB excess and the
    # roughness's several dB.
    TOL_DB = 0.3

    def test_rough_beds_follow_the_rough_image_law(self):
        for sed in ("rock", "medium-sand", "silt"):
            with self.subTest(sediment=sed):
                want, smooth = law_db(sed, 5.0, self.psi)
                got = measured_db(self.tmp.name, "m_" + sed, sed, 5.0)
                print("%-12s second - first (TVG'd energy): %.2f dB; rough image law %.2f dB; smooth image law %.2f dB"
                      % (sed, got, want, smooth))
                self.assertAlmostEqual(got, want, delta=self.TOL_DB)
                # A rough bed loses part of the second bounce outside the beam: below the smooth law.
                self.assertLess(got, smooth - 1.0)

    def test_a_smooth_plane_in_calm_water_is_the_classic_image_law(self):
        # The analytic backscatter law draws a plane (no relief), so each reflection is specular
        # and at wind 0 so is the surface: the ratio is |R|^2 |R_s|^2 exactly (TVG'd energies),
        # the image law the issue quotes, independent of any lobe.
        ph = {"backscatter": {"reflection": 0.6, "rms_slope": 0.15, "lambert_db": -27}}
        got = measured_db(self.tmp.name, "plane", "medium-sand", 0.0, ph)
        want = 20 * math.log10(0.6 * RS)
        print("smooth plane, calm: %.2f dB; image law %.2f dB" % (got, want))
        self.assertAlmostEqual(got, want, delta=self.TOL_DB)

    def test_wind_roughens_the_surface_and_weakens_the_multiple(self):
        # Over silt, whose Kirchhoff lobe is narrow (S_b falls 15 dB within 5 deg of the normal),
        # the surface's lobe decides how much of the second bounce the beam keeps.
        calm = measured_db(self.tmp.name, "calm", "silt", 0.0)
        windy = measured_db(self.tmp.name, "windy", "silt", 12.0)
        want = law_db("silt", 12.0, self.psi)[0] - law_db("silt", 0.0, self.psi)[0]
        print("silt: wind 12 m/s minus calm: %.2f dB (law %.2f dB)" % (windy - calm, want))
        self.assertLess(want, -2.0)
        self.assertAlmostEqual(windy - calm, want, delta=self.TOL_DB)


if __name__ == "__main__":
    unittest.main()
