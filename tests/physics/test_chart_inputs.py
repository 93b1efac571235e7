"""One chart input changed, everything else the same: the echo must change, through `echotwin render`
and through `echotwin replay` (the daemon's own pipeline and engine wiring, server/pipeline.cpp
engine_ping_fn, on a virtual clock). Identical output for different chart inputs fails.

- Sediment: a `route_depths` chart 30 m deep (50 kHz, 12 deg, L1) reporting rock, medium-sand or silt
  (the three once gave byte-identical echoes). Each pair of outputs differs, the bottom echo's S_a
  ranks rock > medium-sand > silt (the Jackson model's order at normal incidence, seabed_integral.py
  gives the values) and each ping names the chart's sediment as the one drawn.
- Point target: the builtin world with and without a wreck (8 m high) under a stationary ship, at L2
  with the point-target phenomenon on. Samples above the seabed echo differ, and only from the
  wreck's top down: the rest is the same, byte for byte (the wreck takes no random draws).
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(__file__)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "integration"))
import seabed_integral as si  # noqa: E402
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402

T0 = 1765627200.0  # 2025-12-13 12:00:00 UTC


def record_file(path, lat, lon, seconds=6.0):
    """A stationary ship for `seconds`: GGA + HDT twice a second, with receive times (docs/protocol.md)."""
    with open(path, "w") as f:
        t = 0.0
        while t <= seconds:
            tod = 12 * 3600 + t
            stamp = "%02d%02d%05.2f" % (int(tod // 3600), int(tod % 3600 // 60), tod % 60)
            f.write("#@ t=%.6f lines=2\n%s%s" % (T0 + t, h.gga(lat, lon, stamp), h.hdt(0.0)))
            t += 0.5


def replay_frames(scene_path, record_path, out_path):
    r = subprocess.run([si.ECHOTWIN, "replay", "--scene", scene_path, "--input", record_path, "--frames-out", out_path,
                        "--frames-format", "ping", "--seed", "3"], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise AssertionError("echotwin replay: " + r.stderr)
    with open(out_path, "rb") as f:
        data = f.read()
    reader = pp.Reader(pp.BytesSocket(data))
    pings = []  # (ping_info, profile6)
    last6 = None
    while True:
        try:
            msg_id, _, _, payload = reader.next(timeout=1.0)
        except ConnectionError:
            break
        if msg_id == pp.PROFILE6:
            last6 = pp.profile6(payload)
        elif msg_id == pp.PING_INFO:
            info = pp.ping_info(payload)
            assert last6 and last6["ping_number"] == info["ping_number"]
            pings.append((info, last6))
    return pings


def load(path):
    with open(path) as f:
        return json.load(f)


class ChartInputs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        si.require_binaries("echotwin")
        cls.tmp = tempfile.mkdtemp(prefix="echotwin-chart-inputs-")

    def write(self, name, scene):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            json.dump(scene, f)
        return path

    def route_scene(self, sediment):
        a, b = [50.0, -10.0], [50.02, -10.0]
        return {"schema": "echotwin.scene/1", "fidelity": "L1",
                "transducer": {"draft_m": 2.5, "frequencies_hz": [50000], "beam_width_deg": 12.0},
                "charts": [{"kind": "route_depths", "points": [a + [32.5], b + [32.5]], "sediment": sediment}],
                "device": {"range_m": 50, "gain": 0, "sound_speed_mps": 1500}, "water": {"sound_speed_mps": 1500},
                "route": {"speed_kn": 10, "loop": False, "waypoints": [a, b]}}

    def test_sediment_changes_the_echo_in_render_and_replay(self):
        names = ["rock", "medium-sand", "silt"]
        rendered, replayed = {}, {}
        rec = os.path.join(self.tmp, "stationary.rec")
        record_file(rec, 50.01, -10.0)
        for s in names:
            path = self.write("route-%s.json" % s, self.route_scene(s))
            rows, samples = si.render(load(path), 6, "L1", tmp=self.tmp)
            self.assertEqual({r["sediment"] for r in rows}, {s})
            rendered[s] = samples
            pings = [p for p in replay_frames(path, rec, os.path.join(self.tmp, "frames-%s" % s)) if p[0]["flags"] & 8]
            self.assertGreaterEqual(len(pings), 6)
            self.assertEqual({p[0]["sediment"] for p in pings}, {s}, "the ping names the sediment the echo was drawn from")
            replayed[s] = pings
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                self.assertNotEqual(rendered[a][0][2], rendered[b][0][2], "render: %s and %s drew the same echo" % (a, b))
                self.assertNotEqual(replayed[a][-1][1]["pwr_results"], replayed[b][-1][1]["pwr_results"],
                                    "replay: %s and %s drew the same echo" % (a, b))
        # And as the seabed model says they differ: the S_a differences (render's samples, gain 0
        # alike) are the Jackson beam integral's, within twice test_seabed_level_l1.py's 0.15 dB.
        sa = {s: 10 * math.log10(si.integrate_sv(*rendered[s][0], 27.0, 39.0)) for s in names}
        beam = si.Beam(12.0)
        want = {s: si.sa_db(beam, si.sigma_b_table(s, 50000.0, 1500.0), 30.0, 0.225, math.degrees(math.acos(1 / 1.3)))
                for s in names}
        for a, b in (("rock", "medium-sand"), ("medium-sand", "silt"), ("rock", "silt")):
            self.assertAlmostEqual(sa[a] - sa[b], want[a] - want[b], delta=0.3, msg="%s - %s" % (a, b))

    def test_a_wreck_changes_the_echo_from_its_top_down(self):
        e, n = 2500.0, -1500.0  # the clay plain, 44.0 m
        lat, lon = h.to_geo(e, n)
        bed_m = h.builtin_depth_m(lat, lon)
        height_m = 8.0
        top_m = bed_m - height_m - 2.5  # below the transducer

        def scene(wrecks):
            return {"schema": "echotwin.scene/1", "fidelity": "L2",
                    "charts": [{"kind": "builtin", "wrecks": wrecks}],
                    "phenomena": {"point_targets": {}},
                    "device": {"range_m": 50, "gain": 0, "sound_speed_mps": 1500}, "water": {"sound_speed_mps": 1500},
                    "route": {"speed_kn": 0.5, "loop": False, "waypoints": [[lat, lon], [lat + 0.01, lon]]}}

        with_w = self.write("wreck.json", scene([{"east_m": e, "north_m": n, "height_m": height_m}]))
        without = self.write("no-wreck.json", scene([]))
        rec = os.path.join(self.tmp, "over-wreck.rec")
        record_file(rec, lat, lon)
        a = [p for p in replay_frames(with_w, rec, os.path.join(self.tmp, "frames-w")) if p[0]["flags"] & 8]
        b = [p for p in replay_frames(without, rec, os.path.join(self.tmp, "frames-n")) if p[0]["flags"] & 8]
        self.assertEqual(len(a), len(b))
        self.assertGreaterEqual(len(a), 6)

        def split(p6):
            step = p6["length_mm"] / 1000.0 / len(p6["pwr_results"])
            above = [u for k, u in enumerate(p6["pwr_results"]) if (k + 0.5) * step < top_m - 0.5]
            wreck = [u for k, u in enumerate(p6["pwr_results"]) if top_m - 0.5 <= (k + 0.5) * step < bed_m - 2.5 - 1.0]
            return above, wreck

        for (ia, pa), (ib, pb) in zip(a, b):
            above_a, wreck_a = split(pa)
            above_b, wreck_b = split(pb)
            self.assertEqual(above_a, above_b, "above the wreck nothing changes")
            self.assertNotEqual(wreck_a, wreck_b, "replay: the wreck under the ship changed nothing")
            self.assertGreater(max(wreck_a), max(wreck_b), "the wreck adds echo between its top and the seabed")
        # render draws it too (the same wiring).
        ra = si.render(load(with_w), 4, "L2", tmp=self.tmp)[1]
        rb = si.render(load(without), 4, "L2", tmp=self.tmp)[1]
        self.assertNotEqual(ra[0][2], rb[0][2], "render: the wreck under the ship changed nothing")


if __name__ == "__main__":
    unittest.main()
