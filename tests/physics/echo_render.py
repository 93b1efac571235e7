"""Shared by the echo physics tests: write a scene, run the real `echotwin render` on it and read
back its per-ping samples (`--samples`: ping,range_start_m,range_step_m,db0,db1,...), and the few
independent re-derivations of the model's inputs the tests compare against (a piston's equivalent
beam angle, a sediment's catalogue row and S_b from `echotwin model`).
"""

import json
import math
import os
import subprocess
import sys

BIN = os.environ.get("ECHOTWIN_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "build", "release", "bin"))
TESTS = os.environ.get("ECHOTWIN_TESTS", os.path.join(os.path.dirname(__file__), ".."))
EXE = os.path.join(BIN, "echotwin")
SCENES = os.path.join(TESTS, "..", "scenes")


def require_binary():
    if not os.access(EXE, os.X_OK):
        print("skipped: %s is not built" % EXE)
        sys.exit(77)


def flat_scene(depth_below_surface_m, sediment, fidelity="L1", phenomena=None, water=None, draft_m=2.5,
               frequency_hz=50000, beam_width_deg=12.0, range_m=50, speed_kn=0.0, samples=1000, ping_rate_hz=2.0):
    """A route_depths chart of constant depth and one sediment (also the scene's default sediment,
    so the engine draws it whether or not it takes the chart's sediment per ping)."""
    ph = {"default_sediment": sediment}
    ph.update(phenomena or {})
    w = {"sound_speed_mps": 1500.0}
    w.update(water or {})
    return {
        "schema": "echotwin.scene/1",
        "name": "physics test: flat %s at %.1f m" % (sediment, depth_below_surface_m),
        "ship": {"name": "test", "keel_draft_m": draft_m + 0.5},
        "transducer": {"draft_m": draft_m, "frequencies_hz": [frequency_hz], "beam_width_deg": beam_width_deg},
        "charts": [{"kind": "route_depths", "sediment": sediment, "corridor_half_width_m": 3000,
                    "points": [[50.1, -10.2, depth_below_surface_m], [50.1, -9.9, depth_below_surface_m]]}],
        "device": {"range_m": range_m, "gain": 5, "samples_per_ping": samples, "sound_speed_mps": 1500.0,
                   "max_ping_rate_hz": ping_rate_hz},
        "route": {"speed_kn": speed_kn, "loop": False, "waypoints": [[50.1, -10.19], [50.1, -9.91]]},
        "fidelity": fidelity,
        "water": w,
        "phenomena": ph,
    }


def render_samples(tmp, tag, scene, pings, fidelity=None, seed=1, scene_path=None):
    """Runs `echotwin render` and returns (range_start_m, range_step_m, [[db per sample] per ping])."""
    if scene_path is None:
        scene_path = os.path.join(tmp, tag + ".json")
        with open(scene_path, "w") as f:
            json.dump(scene, f)
    out = os.path.join(tmp, tag + ".samples")
    cmd = [EXE, "render", "--scene", scene_path, "--pings", str(pings), "--fidelity", fidelity or scene["fidelity"],
           "--png", os.path.join(tmp, tag + ".png"), "--samples", out, "--seed", str(seed)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise AssertionError("echotwin render failed (%d): %s" % (r.returncode, r.stderr))
    rows = []
    with open(out) as f:
        for line in f:
            v = line.rstrip("\n").split(",")
            rows.append((float(v[1]), float(v[2]), [float(x) for x in v[3:]]))
    assert rows, "no pings"
    return rows[0][0], rows[0][1], [r[2] for r in rows]


def model_json(*args):
    r = subprocess.run([EXE, "model", *args, "--format", "json"], capture_output=True, text=True, timeout=60)
    if r.returncode != 0:
        raise AssertionError("echotwin model %s failed: %s" % (" ".join(args), r.stderr))
    return json.loads(r.stdout)


def sediment_row(name):
    for s in model_json("sediments"):
        if s["name"] == name:
            return s
    raise AssertionError("no sediment %s in `echotwin model sediments`" % name)


def sb_db(name, frequency_hz, grazing_deg, sound_speed_mps=1500.0):
    j = model_json("backscatter", "--sediment", name, "--frequency-hz", str(frequency_hz), "--grazing-deg",
                   str(grazing_deg), "--sound-speed-mps", str(sound_speed_mps))
    return j["points"][0]["sb_db"]


def j1(x, n=400):
    """Bessel J1 by its integral (1/pi) int_0^pi cos(t - x sin t) dt (midpoint rule; exact to
    ~1e-12 for the x < 40 used here)."""
    h = math.pi / n
    return sum(math.cos((i + 0.5) * h - x * math.sin((i + 0.5) * h)) for i in range(n)) * h / math.pi


def piston_psi_sr(beam_width_deg):
    """Equivalent two-way beam angle of a baffled piston whose one-way -3 dB full width is given:
    ka from 2 J1(x) / x = 1/sqrt(2) at x = ka sin(width / 2), then psi = 2 pi int b^4 sin(th) dth."""
    lo, hi = 1.0, 2.5
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if 2 * j1(mid) / mid > 1 / math.sqrt(2):
            lo = mid
        else:
            hi = mid
    ka = lo / math.sin(math.radians(beam_width_deg) / 2)
    n = 3000
    h = (math.pi / 2) / n
    s = 0.0
    for i in range(n):
        th = (i + 0.5) * h
        x = ka * math.sin(th)
        b = 2 * j1(x, 120) / x
        s += b ** 4 * math.sin(th)
    return 2 * math.pi * s * h


def lin(db):
    return 10.0 ** (db / 10.0)
