"""Single fish persist in the world, so a ship passing over one draws an arch (docs/model.md "Fish in
the world"), through `echotwin render --samples` at L2.

The ship sails at v = 4 kn (2.058 m/s, 1.029 m per 0.5 s ping) over 40 m of water with single fish
at 15-25 m (density 5e-4 per m^3), under a vertical 30 deg beam. A fish fixed at horizontal
distance y across the track and depth h below the transducer, passed at time t0, lies at range
    r(t)^2 = (h^2 + y^2) + v^2 (t - t0)^2,
so the ranges of its echo over successive pings form an arch, and r^2 is quadratic in t with the
coefficient v^2 whatever h, y and t0: 1.0589 m^2 per ping^2. The test links echo peaks from ping to
ping into tracks, takes the longest, and fits r^2 = a + b t + c t^2 (least squares): c = v^2.

Tolerance on c, from what the echo's peak adds to the fish's range r:
  - the peak sample's quantisation (uniform over a 0.05 m step: sd 0.05 / sqrt 12 = 0.0144 m, so
    sd(r^2) = 2 r 0.0144 m): 3 standard errors of c from the fit's own design (computed below);
  - the peak lies a constant part c_p of the pulse behind the fish (0 <= c_p <= c tau / 2 =
    0.225 m): (r + c_p)^2 = r^2 + 2 c_p r and r ~ r0 + v^2 t^2 / (2 r0) moves the quadratic
    coefficient by c_p v^2 / r0: at most 0.225 / 15 = 1.5 % of v^2 for fish 15 m or deeper.
A fish drawn afresh each ping (not fixed in the world) gives no track longer than a ping or two.
"""

import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import echo_render as er  # noqa: E402

V_MPS = 4.0 * 1852.0 / 3600.0
PING_S = 0.5
V_PER_PING = V_MPS * PING_S
FISH = {"density_per_m3": 0.0005, "min_depth_m": 15.0, "max_depth_m": 25.0}


def scene(fish):
    ph = {"fish": FISH} if fish else {}
    return er.flat_scene(42.5, "medium-sand", fidelity="L2", beam_width_deg=30.0, range_m=50, speed_kn=4.0, phenomena=ph)


def peaks(samples, noise, start, step):
    """Ranges of the local maxima 20 dB over the noise between 10 and 30 m (the fish's band seen
    under a 30 deg beam; the seabed starts at 40 m)."""
    out = []
    for k in range(1, len(samples) - 1):
        r = start + k * step
        if 10.0 < r < 30.0 and samples[k] - noise[k] > 20.0 and samples[k] > samples[k - 1] and samples[k] >= samples[k + 1]:
            out.append(r)
    return out


def tracks(per_ping, step_m):
    """Greedy ping-to-ping linking: a peak continues the track whose predicted range it is nearest
    to, within a gate; others start tracks. Returns [(first ping, [ranges])]. The prediction is the
    last range for a track of one peak (gate: a fish's range changes by at most v sin(30 deg) =
    0.51 m per ping at the beam's edge; 0.6 m), else the straight line through the last two (gate:
    the arch's second difference, at most v^2 / r0 = 0.07 m for fish 15 m or deeper, plus three
    peak quantisations of a step: 0.07 + 1.5 x 0.05 = 0.145 m; 0.15 m)."""
    done, live = [], []
    for i, rs in enumerate(per_ping):
        nxt, used = [], set()
        for first, seq in live:
            pred = seq[-1] if len(seq) < 2 else 2 * seq[-1] - seq[-2]
            gate_m = 0.6 if len(seq) < 2 else 0.07 + 1.5 * step_m + 1e-9
            best = min(((abs(r - pred), j) for j, r in enumerate(rs) if j not in used), default=None)
            if best and best[0] <= gate_m:
                used.add(best[1])
                nxt.append((first, seq + [rs[best[1]]]))
            else:
                done.append((first, seq))
        nxt += [(i, [r]) for j, r in enumerate(rs) if j not in used]
        live = nxt
    return done + live


def fit_quadratic(ts, ys):
    """Least squares y = a + b t + c t^2; returns (c, the standard error of c per unit sd of y)."""
    n = len(ts)
    s = [sum(t ** k for t in ts) for k in range(5)]
    m = [[s[0], s[1], s[2]], [s[1], s[2], s[3]], [s[2], s[3], s[4]]]
    rhs = [sum(y * t ** k for t, y in zip(ts, ys)) for k in range(3)]

    def det3(a):
        return (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))

    d = det3(m)
    mc = [row[:2] + [rhs[i]] for i, row in enumerate(m)]
    c = det3(mc) / d
    # (M^-1)[2][2] = the cofactor of m[2][2] over det: the variance of c per unit variance of y.
    var_c = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / d
    assert n >= 3
    return c, math.sqrt(var_c)


class FishArch(unittest.TestCase):
    def test_a_passing_ship_draws_an_arch_over_a_fish(self):
        er.require_binary()
        tmp = tempfile.mkdtemp(prefix="echotwin-fish-arch-")
        start, step, pings = er.render_samples(tmp, "fish", scene(True), 200)
        _, _, quiet = er.render_samples(tmp, "nofish", scene(False), 1)
        noise = quiet[0]
        per_ping = [peaks(p, noise, start, step) for p in pings]
        self.assertGreater(sum(map(len, per_ping)), 20, "hardly any fish echoes")
        first, seq = max(tracks(per_ping, step), key=lambda t: len(t[1]))
        # Under the 30 deg beam a fish 15 m below stays in it over 2 x 15 tan 30 = 17 m, 16 pings.
        self.assertGreaterEqual(len(seq), 12, "no fish seen ping after ping (longest track %d pings)" % len(seq))
        ts = list(range(first, first + len(seq)))
        # An arch: its range falls to one minimum and rises again (within a sample's step of noise).
        low = min(range(len(seq)), key=lambda i: seq[i])
        self.assertTrue(0 < low < len(seq) - 1, "no arch: the minimum at the track's end (%s)" % seq)
        for i in range(1, low + 1):
            self.assertLessEqual(seq[i], seq[i - 1] + step + 1e-9, seq)
        for i in range(low + 1, len(seq)):
            self.assertGreaterEqual(seq[i], seq[i - 1] - step - 1e-9, seq)
        self.assertGreater(max(seq[0], seq[-1]) - seq[low], 0.5, "a flat track, not an arch: %s" % seq)
        c, se_unit = fit_quadratic(ts, [r * r for r in seq])
        sd_r2 = 2 * max(seq) * step / math.sqrt(12)
        tol = 3 * se_unit * sd_r2 + 0.015 * V_PER_PING ** 2
        self.assertAlmostEqual(c, V_PER_PING ** 2, delta=tol, msg="r^2 against ping: %s" % seq)


if __name__ == "__main__":
    unittest.main()
