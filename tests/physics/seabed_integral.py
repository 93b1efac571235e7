"""The seabed echo's level by the Jackson beam integral, written from the model's equations
(acoustics.md §1.6, docs/model.md "The charts' seabed in the echo"), not from the engine's C++,
plus the shared pieces of the physics tests that drive `echotwin render`.

The quantity compared is the echo's area backscattering strength: the displayed Sv (TVG'd, gain
removed) integrated over range across the bottom echo,

    S_a = 10 log10 integral Sv dr          (dB re 1 m^2/m^2, an echo integrator's s_a)

For a plane at perpendicular distance P under an untilted axisymmetric beam, a rect pulse of length
L = c tau / 2 and the 20 log R TVG, the received intensity (re the source level) is
I(r) = integral over [r - L, r] of K, K(r') = 2 pi sigma_b(theta) b^4(theta) r'^-3 (cos theta = P/r'),
and Sv(r) = I(r) r^2 / (L psi). Integrating over r and substituting dr'/r' = tan(theta) dtheta:

    S_a = (2 pi / psi) integral_0^theta_max sigma_b(theta) b^4(theta) tan(theta)
                                              (1 + L/r + L^2 / (3 r^2)) dtheta,    r = P / cos(theta)

independent of the depth and pulse but for the small last factor. Absorption cancels against the
TVG's 2 alpha R but for 2 alpha (r - r') <= 2 alpha L. The transducer rise, the receiver smoothing
and the seabed relief are convolutions in range of unit area: they move the echo's energy by
centimetres and leave its integral alone (the r^2 weighting changes by (s/r)^2 for a smoothing of
rms s). b is the baffled piston's 2 J1(x)/x, x = ka sin(theta), ka from the full one-way -3 dB beam
width; psi = 2 pi integral b^4 sin(theta) dtheta over the hemisphere (the equivalent two-way beam
angle); the pattern is floored at the scene's side-lobe floor as real transducers are.

sigma_b comes from the product's own Jackson model (`echotwin model backscatter`, checked against
APL-UW TR 9407 in tests/unit/core_seabed_test.cpp); everything after it, from the chart's sediment
name to the displayed samples, is what these tests check.
"""

import csv
import json
import math
import os
import subprocess
import sys
import tempfile

BIN = os.environ.get("ECHOTWIN_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "build", "release", "bin"))
ECHOTWIN = os.path.join(BIN, "echotwin")


def require_binaries(*names):
    for n in names or ("echotwin",):
        if not os.access(os.path.join(BIN, n), os.X_OK):
            print("skipped: %s not built in %s" % (n, BIN))
            sys.exit(77)


def j1(x, n=96):
    """Bessel J1 by the trapezoid rule on (1/pi) integral_0^pi cos(t - x sin t) dt: the integrand is
    smooth and periodic, so the rule converges geometrically once n exceeds |x| (|x| <= 20 here)."""
    h = math.pi / n
    s = 0.5 * (math.cos(0.0) + math.cos(math.pi))
    for i in range(1, n):
        t = i * h
        s += math.cos(t - x * math.sin(t))
    return s * h / math.pi


def jinc(x):
    return 1.0 - x * x / 8.0 if abs(x) < 1e-4 else 2.0 * j1(x) / x


def x_3db():
    """2 J1(x)/x = 10^(-3/20) by bisection (~1.616)."""
    target = 10 ** (-3 / 20)
    lo, hi = 1.0, 2.5
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if jinc(mid) > target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def ka_from_beam_width(beam_width_deg):
    return x_3db() / math.sin(math.radians(beam_width_deg) / 2)


def psi_sr(ka, n=6000):
    """Equivalent two-way beam angle: 2 pi integral_0^(pi/2) b^4 sin(theta) dtheta (midpoint rule)."""
    h = (math.pi / 2) / n
    return 2 * math.pi * h * sum(jinc(ka * math.sin((i + 0.5) * h)) ** 4 * math.sin((i + 0.5) * h) for i in range(n))


class Beam:
    """The two-way pattern b^4 of one beam on a fine incidence grid (it is reused for every sediment)."""

    def __init__(self, beam_width_deg, floor_db=-60.0, theta_max_deg=40.0, step_deg=0.01):
        self.ka = ka_from_beam_width(beam_width_deg)
        self.psi = psi_sr(self.ka)
        self.step = math.radians(step_deg)
        self.n = int(round(theta_max_deg / step_deg))
        floor = 10 ** (floor_db / 10)
        self.theta = [(i + 0.5) * self.step for i in range(self.n)]
        self.b4 = [max(jinc(self.ka * math.sin(t)) ** 4, floor) for t in self.theta]


def sigma_b_table(sediment, frequency_hz, sound_speed_mps, step_deg=0.01):
    """Linear sigma_b against incidence (deg) on [0, 90] from `echotwin model backscatter`."""
    out = subprocess.run([ECHOTWIN, "model", "backscatter", "--sediment", sediment, "--frequency-hz", str(frequency_hz),
                          "--sound-speed-mps", "%.6f" % sound_speed_mps, "--grazing-deg", "45:90:%g" % step_deg],
                         capture_output=True, text=True, timeout=60)
    if out.returncode != 0:
        raise AssertionError("echotwin model backscatter %s: %s" % (sediment, out.stderr))
    rows = list(csv.DictReader(out.stdout.splitlines()))
    inc = [90.0 - float(r["grazing_deg"]) for r in rows]
    sig = [10 ** (float(r["sb_db"]) / 10) if r["sb_db"] else 0.0 for r in rows]
    pairs = sorted(zip(inc, sig))
    return [p[0] for p in pairs], [p[1] for p in pairs]


def interp(xs, ys, x):
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    step = xs[1] - xs[0]
    i = min(int((x - xs[0]) / step), len(xs) - 2)
    f = (x - xs[i]) / (xs[i + 1] - xs[i])
    return ys[i] + f * (ys[i + 1] - ys[i])


def sa_db(beam, sigma, perpendicular_m, pulse_m, theta_max_deg):
    """S_a of the module docstring (dB) for a sigma_b table (incidence_deg list, sigma list)."""
    xs, ys = sigma
    total = 0.0
    lim = math.radians(theta_max_deg)
    for t, b4 in zip(beam.theta, beam.b4):
        if t > lim:
            break
        r = perpendicular_m / math.cos(t)
        q = pulse_m / r
        total += interp(xs, ys, math.degrees(t)) * b4 * math.tan(t) * (1 + q + q * q / 3)
    return 10 * math.log10(2 * math.pi / beam.psi * total * beam.step)


def catalogue():
    """Every catalogue sediment's canonical name (`echotwin model sediments`)."""
    out = subprocess.run([ECHOTWIN, "model", "sediments", "--format", "json"], capture_output=True, text=True, timeout=30)
    if out.returncode != 0:
        raise AssertionError("echotwin model sediments: " + out.stderr)
    data = json.loads(out.stdout)
    rows = data["sediments"] if isinstance(data, dict) else data
    return [r["name"] for r in rows]


def mackenzie_mps(t_c, s_psu, d_m):
    """Mackenzie (1981) nine-term sound speed."""
    return (1448.96 + 4.591 * t_c - 5.304e-2 * t_c ** 2 + 2.374e-4 * t_c ** 3 + 1.340 * (s_psu - 35) + 1.630e-2 * d_m
            + 1.675e-7 * d_m ** 2 - 1.025e-2 * t_c * (s_psu - 35) - 7.139e-13 * t_c * d_m ** 3)


def render(scene, pings, fidelity, seed=1, tmp=None, extra=()):
    """Runs `echotwin render` on a scene dict; returns (csv rows, sample rows [(start, step, [dB...])])."""
    own = tmp is None
    tmp = tmp or tempfile.mkdtemp(prefix="echotwin-physics-")
    path = os.path.join(tmp, "scene-%s-%d.json" % (fidelity, os.getpid()))
    with open(path, "w") as f:
        json.dump(scene, f)
    out = {k: os.path.join(tmp, "out-%s.%s" % (fidelity, k)) for k in ("png", "csv", "samples")}
    r = subprocess.run([ECHOTWIN, "render", "--scene", path, "--pings", str(pings), "--fidelity", fidelity,
                        "--seed", str(seed), "--png", out["png"], "--csv", out["csv"], "--samples", out["samples"],
                        "--width", "64", "--height", "32", *extra], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise AssertionError("echotwin render failed (%d): %s" % (r.returncode, r.stderr))
    with open(out["csv"]) as f:
        rows = list(csv.DictReader(f))
    samples = []
    with open(out["samples"]) as f:
        for line in f:
            v = line.rstrip("\n").split(",")
            samples.append((float(v[1]), float(v[2]), [float(x) for x in v[3:]]))
    if own:
        for p in out.values():
            os.remove(p)
        os.remove(path)
        os.rmdir(tmp)
    return rows, samples


def integrate_sv(start_m, step_m, db, r0_m, r1_m, gain_db=0.0):
    """integral of Sv dr over sample centres in [r0, r1] (linear, m^-1 * m), gain removed."""
    s = 0.0
    for k, v in enumerate(db):
        r = start_m + k * step_m
        if r0_m <= r <= r1_m:
            s += 10 ** ((v - gain_db) / 10) * step_m
    return s


# ---------------------------------------------------------------- a flat seabed of sediment zones

ORIGIN = (50.10, -10.10)  # the builtin world's origin (docs/scene.md)


def north_of(origin, north_m):
    """The point north_m north of origin (WGS 84 meridian arc, Bowring's series to the metre's
    thousandth over the tens of km used here)."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    lat = origin[0]
    for _ in range(3):  # meridian radius at the mid latitude
        mid = math.radians(0.5 * (origin[0] + lat))
        m = a * (1 - e2) / (1 - e2 * math.sin(mid) ** 2) ** 1.5
        lat = origin[0] + math.degrees(north_m / m)
    return [lat, origin[1]]


def zones_scene(sediments, zone_m, speed_kn, max_ping_rate_hz, fidelity, frequency_hz=50000.0, beam_deg=12.0,
                chart_depth_m=32.5, phenomena=None, lead_m=0.0):
    """A flat builtin seabed (chart_depth_m everywhere: no regional slope, shoal, or channel) with one
    disc of each sediment, zone_m across, centred one after the other on a line running north from the
    world's origin, and a route along it at speed_kn. The device's 1500 m/s matches the water's, so
    device range is true range. lead_m: route start before the first zone."""
    total = zone_m * len(sediments)
    zones = [{"east_m": 0.0, "north_m": (i + 0.5) * zone_m, "radius_m": 0.5 * zone_m, "sediment": s}
             for i, s in enumerate(sediments)]
    scene = {
        "schema": "echotwin.scene/1",
        "name": "flat sediment zones",
        "transducer": {"draft_m": 2.5, "frequencies_hz": [frequency_hz], "beam_width_deg": beam_deg},
        "charts": [{"kind": "builtin", "coverage_radius_m": total + lead_m + 5000.0,
                    "slope": {"mid_depth_m": chart_depth_m, "half_range_m": 0.0},
                    "shoal": {"peak_depth_m": chart_depth_m, "rock_radius_m": 0.0},
                    "channel": {"centre_east_m": 900000.0, "half_width_m": 0.0, "taper_m": 0.0, "depth_m": 0.0},
                    "west_sediment": "medium-sand", "east_sediment": "medium-sand",
                    "sediment_zones": zones}],
        "device": {"range_m": 50, "gain": 5, "sound_speed_mps": 1500, "max_ping_rate_hz": max_ping_rate_hz},
        "fidelity": fidelity,
        "water": {"sound_speed_mps": 1500},
        "route": {"speed_kn": speed_kn, "loop": False,
                  "waypoints": [north_of(ORIGIN, -lead_m), north_of(ORIGIN, total + 1000.0)]},
    }
    if phenomena:
        scene["phenomena"] = phenomena
    return scene


PULSE_50M_SCALE_S = 0.3e-3  # the device's pulse on the 20-50 m scales (core/sounder/device.cpp, docs/scene.md)


def echo_sa_by_sediment(rows, samples, perpendicular_m, window):
    """{sediment: [linear S_a of each ping]} over [P - window[0], P * window[1]] (device = true range)."""
    out = {}
    for row, (start, step, db) in zip(rows, samples):
        if not row["sediment"]:
            continue
        out.setdefault(row["sediment"], []).append(
            integrate_sv(start, step, db, perpendicular_m - window[0], perpendicular_m * window[1]))
    return out


def check_statistical_level(test, fidelity, phenomena, pings_per_sediment=200, k_sigma=4.0, l1_tol_db=0.15):
    """Every catalogue sediment's mean S_a at a speckled level (L2, L3) against the beam integral.

    The ship moves 13.7 m between pings (40 kn, 1.5 pings/s), more than two of the 5.7 m cells
    that fix L2's speckle and L3's scatterers to the seabed at 30 m under a 12 deg beam (docs/model.md
    "Speckle and motion", "L3's seabed"), so every ping is a new, independent realisation. One
    ping's S_a is an integral over the echo of an intensity whose relative standard deviation is at
    most 1 (exponential speckle at L2; at L3 a sum of random-phase phasors, E|sum|^4 =
    2 (sum |a|^2)^2 - sum |a|^4 <= 2 (sum |a|^2)^2), and an integral of such terms, however
    correlated, has relative standard deviation <= 1 too (Minkowski). The mean of N independent
    pings then lies within k/sqrt(N) of the true mean (k = 4: the normal approximation's tail is
    6e-5 per side, 0.5 % for the 80 sides of 40 sediments; the mean of 200 has skewness <= 0.14);
    on top, the L1 comparison's 0.15 dB (test_seabed_level_l1.py). Per-ping averaging along the
    echo only narrows the spread, so this bound holds whatever the level's speckle correlation.
    """
    sediments = catalogue()
    step_m = 40 * 1852 / 3600 / 1.5
    zone_m = step_m * (pings_per_sediment + 2)
    scene = zones_scene(sediments, zone_m, 40.0, 1.5, fidelity, phenomena=phenomena)
    scene["device"]["samples_per_ping"] = 250  # cell-averaged samples integrate exactly at any step
    pings = int(zone_m * len(sediments) / step_m) + 2
    rows, samples = render(scene, pings, fidelity)
    per = echo_sa_by_sediment(rows, samples, 30.0, (3.0, 1.3))
    test.assertEqual(sorted(per), sorted(sediments))
    beam = Beam(12.0)
    pulse_m = 1500.0 * PULSE_50M_SCALE_S / 2
    theta_max = math.degrees(math.acos(1 / 1.3))
    bad, worst = {}, 0.0
    for s in sediments:
        vals = per[s][1:-1]  # the first and last may straddle a zone edge in time
        n = len(vals)
        test.assertGreaterEqual(n, pings_per_sediment - 4, s)
        mean = sum(vals) / n
        got = 10 * math.log10(mean)
        want = sa_db(beam, sigma_b_table(s, 50000.0, 1500.0), 30.0, pulse_m, theta_max)
        rel = k_sigma / math.sqrt(n)
        lo = want + 10 * math.log10(max(1e-9, 1 - rel)) - l1_tol_db
        hi = want + 10 * math.log10(1 + rel) + l1_tol_db
        worst = max(worst, abs(got - want))
        if not lo <= got <= hi:
            bad[s] = (round(got, 2), round(want, 2), round(lo, 2), round(hi, 2))
        # And it is a speckled level: the pings are not all the same.
        test.assertGreater(max(vals) / min(vals), 1.5, s)
    test.assertFalse(bad, "%s mean S_a (render, integral, allowed lo, hi) dB" % fidelity)
    print("%s: %d sediments x %d pings, worst |mean S_a - integral| %.2f dB (allowed about +%.2f / -%.2f)" % (
        fidelity, len(sediments), pings_per_sediment, worst, 10 * math.log10(1 + rel) + l1_tol_db,
        -10 * math.log10(1 - rel) + l1_tol_db))
