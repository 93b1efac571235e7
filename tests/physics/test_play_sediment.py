"""The chart's seabed reaches the echo in `echotwind --play` too (the daemon's own input from a record
file, issue 15 item 1's list of paths): a stationary ship played back over a route_depths chart that
reports rock, then the same over silt (30 m below the transducer, 50 kHz, 12 deg, L1). Over the
daemon's sockets: /api/state's sounding and each Ping-protocol echotwin_ping_info name the sediment
the engine drew, and the echogram frames' bottom-echo S_a differ as the Jackson beam integral says
(rock - silt, within 0.3 dB as tests/physics/test_chart_inputs.py derives it).
"""

import json
import math
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "integration"))
import seabed_integral as si  # noqa: E402
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402
from test_chart_inputs import record_file  # noqa: E402

SHIP = (50.01, -10.0)


def scene(sediment):
    a, b = [50.0, -10.0], [50.02, -10.0]
    return {"schema": "echotwin.scene/1", "fidelity": "L1",
            "transducer": {"draft_m": 2.5, "frequencies_hz": [50000], "beam_width_deg": 12.0},
            "charts": [{"kind": "route_depths", "points": [a + [32.5], b + [32.5]], "sediment": sediment}],
            "device": {"range_m": 50, "gain": 0, "sound_speed_mps": 1500}, "water": {"sound_speed_mps": 1500},
            "route": {"speed_kn": 10, "loop": False, "waypoints": [a, b]}}


class PlaySediment(unittest.TestCase):
    def test_play_draws_the_charts_sediment(self):
        si.require_binaries("echotwind", "echotwin")
        tmp = tempfile.mkdtemp(prefix="echotwin-play-sediment-")
        rec = os.path.join(tmp, "stationary.rec")
        record_file(rec, *SHIP, seconds=30.0)
        sa = {}
        for sediment in ("rock", "silt"):
            path = os.path.join(tmp, sediment + ".json")
            with open(path, "w") as f:
                json.dump(scene(sediment), f)
            with h.Daemon("--play", rec, "--play-speed", "1", "--seed", "3", scene=path) as d:
                st = d.wait_for(lambda s: s["sounding"].get("sediment") == sediment and s["sounding"].get("detected"),
                                timeout=15, what="the state's sounding over %s" % sediment)
                self.assertEqual(st["sounding"]["sediment"], sediment)
                r = pp.Reader(d.connect_echogram())
                got = []
                while len(got) < 2:
                    _, _, _, payload6 = r.next_of({pp.PROFILE6}, timeout=10)
                    p6 = pp.profile6(payload6)
                    _, _, _, payloadi = r.next_of({pp.PING_INFO}, timeout=5)
                    info = pp.ping_info(payloadi)
                    self.assertEqual(info["ping_number"], p6["ping_number"])
                    self.assertEqual(info["sediment"], sediment, "the ping names the sediment the echo was drawn from")
                    if info["flags"] & 1:
                        lo, hi = p6["min_pwr_db"], p6["max_pwr_db"]
                        db = [lo + (hi - lo) * u / 65535.0 for u in p6["pwr_results"]]
                        step = p6["length_mm"] / 1000.0 / len(db)
                        start = p6["start_mm"] / 1000.0 + 0.5 * step
                        got.append(10 * math.log10(si.integrate_sv(start, step, db, 27.0, 39.0)))
                sa[sediment] = got[-1]
        beam = si.Beam(12.0)
        want = {s: si.sa_db(beam, si.sigma_b_table(s, 50000.0, 1500.0), 30.0, 0.225, math.degrees(math.acos(1 / 1.3)))
                for s in sa}
        print("rock - silt S_a: --play %.2f dB, integral %.2f dB" % (sa["rock"] - sa["silt"], want["rock"] - want["silt"]))
        self.assertGreater(abs(want["rock"] - want["silt"]), 3.0)
        self.assertAlmostEqual(sa["rock"] - sa["silt"], want["rock"] - want["silt"], delta=0.3)


if __name__ == "__main__":
    unittest.main()
