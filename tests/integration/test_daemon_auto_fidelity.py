"""Fidelity from demand (docs/scene.md "fidelity": "auto", docs/performance.md "Fidelity from
demand"): a ship whose scene says "auto" with an accuracy budget computes the depth only while
nobody watches its echogram, and the level the budget needs from the next ping after a console
(or a Ping-protocol client) connects; its frames carry that level, and /api/state and /metrics say
which level runs and why.

The budget: depth within 0.1 m and echo level within 0.2 dB of L3. By the shipped trade table
(server/demand.cpp level_table, from docs/performance.md "Trade-off table") the depth alone is
3.7 cm from L3's (inside 0.1 m), and only L3 itself is within 0.2 dB (L1 0.34 dB, L2 0.31 dB):
so depth_only unwatched, L3 watched.
"""

import json
import os
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
from test_console_ws import Ws  # noqa: E402  (the minimal RFC 6455 client and the ETP1 decoder)
from test_console_ws import decode_ping  # noqa: E402,F401

SCENE = {
    "schema": "echotwin.scene/1",
    "name": "auto",
    "charts": [{"kind": "builtin"}],
    "device": {"range_m": 50},
    "fidelity": "auto",
    "accuracy": {"depth_error_m": 0.1, "echo_level_error_db": 0.2},
}
L3 = 3  # docs/protocol.md "Console WebSocket" byte 78
LAT, LON = 50.10, -10.10


class AutoFidelity(unittest.TestCase):
    def test_depth_only_unwatched_and_the_budgets_level_when_watched(self):
        with tempfile.TemporaryDirectory() as tmp:
            scene = os.path.join(tmp, "scene.json")
            with open(scene, "w") as f:
                json.dump(SCENE, f)
            with h.Daemon(scene=scene) as d:
                stop = threading.Event()

                def feed():
                    while not stop.is_set():
                        d.send(h.gga(LAT, LON) + h.hdt(90.0))
                        time.sleep(0.25)

                threading.Thread(target=feed, daemon=True).start()
                try:
                    self.check(d)
                finally:
                    stop.set()

    def check(self, d):
        # Nobody watches: the depth only, and still a depth (the chart's) on the NMEA side.
        s = d.wait_for(lambda s: s["fidelity"]["pings_by_level"]["depth_only"] >= 3
                       and s["sounding"]["depth_below_transducer_m"] is not None, what="depth-only pings")
        fid = s["fidelity"]
        self.assertEqual(fid["mode"], "auto")
        self.assertEqual(fid["level"], "depth_only", fid)
        self.assertIn("nobody watches", fid["reason"])
        self.assertEqual(fid["pings_by_level"]["L3"], 0, fid)
        self.assertEqual(fid["accuracy"], {"depth_error_m": 0.1, "echo_level_error_db": 0.2})
        truth = h.builtin_depth_m(LAT, LON) - h.DEFAULT_DRAFT_M
        self.assertAlmostEqual(s["sounding"]["depth_below_transducer_m"], truth, delta=h.imo_tolerance_m(truth))
        m = d.http_get("/metrics?ship=0")  # one ship, unlabelled (plain /metrics labels each ship)
        self.assertIn('echotwin_fidelity_level{level="depth_only",reason="auto, nobody watches the echogram', m)
        self.assertIn('echotwin_fidelity_level{level="L3"} 0', m)

        # A console connects: the next ping is L3, with samples, and its frame says so.
        ws = Ws(d.http_port)
        self.assertEqual(ws.status, 101)
        try:
            first = ws.recv_ping()
            frame = first
            while not frame["samples"]:
                frame = ws.recv_ping()
            # "On the next ping": the first frame may be the ping begun before the console was
            # counted; the one after it is L3.
            self.assertLessEqual(frame["number"], first["number"] + 1, "samples came back late")
            self.assertEqual(frame["fidelity"], L3)
            self.assertGreater(len(frame["samples"]), 100)
            fid = d.state()["fidelity"]
            self.assertEqual(fid["level"], "L3", fid)
            self.assertIn("echogram watched", fid["reason"])
            self.assertEqual(fid["consumers"]["console"], 1)
            self.assertIn('echotwin_fidelity_level{level="L3",reason="auto, echogram watched', d.http_get("/metrics?ship=0"))
        finally:
            ws.close()

        # The console goes: back to the depth only.
        d.wait_for(lambda s: s["fidelity"]["consumers"]["console"] == 0 and s["fidelity"]["level"] == "depth_only",
                   what="depth only again")
        # A Ping-protocol client is a consumer too.
        e = d.connect_echogram()
        d.wait_for(lambda s: s["fidelity"]["level"] == "L3" and s["fidelity"]["consumers"]["echogram"] == 1,
                   what="L3 for the echogram client")
        e.close()


if __name__ == "__main__":
    unittest.main()
