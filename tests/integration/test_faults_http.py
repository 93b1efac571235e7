"""Instructor faults over HTTP (issue 17, server/faults.hpp): POST /api/faults on a running
daemon changes what its sounder reports, and the change shows in the NMEA DPT, /api/state, the
console's state and the logbook's `faults` column. One implementation serves the DDS bus too.

Depth offset, frozen depth, lost bottom and spikes each checked against the chart's truth of the
position fed (the builtin world, echotwin_harness.builtin_depth_m) with IMO's accuracy; refusals
(bad value, unknown fault, unknown key) are 400 and change nothing; a server bound to a
non-loopback address refuses a POST without the token (403), as PUT /api/settings does."""

import json
import os
import sqlite3
import sys
import tempfile
import time
import unittest
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

P1 = h.to_geo(-3000.0, -3000.0)   # flat, about 15.5 m below the surface
P2 = h.to_geo(0.0, -3000.0)       # flat, about 30 m
TOKEN = "faults-test-token"
SETTLE_S = 2.0   # a change reaches the NMEA after the next ping (< 1 s) and the next 1 s output tick


def expected_dpt(pos):
    """Depth below the transducer the sounder should report there (chart minus the 2.5 m draft)."""
    return h.builtin_depth_m(*pos) - h.DEFAULT_DRAFT_M


def dpt_after(dpt, t0, n=1, timeout=8.0):
    """The first n DPT depths that arrived after t0 + SETTLE_S (None: an empty depth field)."""
    return dpt.after(t0 + SETTLE_S, n, timeout=SETTLE_S + timeout, poll_s=0.1)


def post(port, body, token=None):
    req = urllib.request.Request("http://127.0.0.1:%d/api/faults" % port, data=json.dumps(body).encode(), method="POST",
                                 headers={"Content-Type": "application/json"})
    if token:
        req.add_header("Authorization", "Bearer " + token)
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"{}")


class FaultsOverHttp(unittest.TestCase):
    def test_faults(self):
        tmp = tempfile.mkdtemp(prefix="echotwin_faults_")
        logbook = os.path.join(tmp, "logbook.sqlite")
        cfg = os.path.join(tmp, "daemon.json")
        with open(cfg, "w") as f:
            json.dump({"schema": "echotwin.daemon/1", "control_token": TOKEN}, f)
        open_port = h.free_port()
        with h.Daemon("--config", cfg, "--logbook", logbook, "--http", "0.0.0.0:%d" % open_port) as d, \
                h.Feed(d, pos=P1, period_s=0.25) as feed:
            dpt = h.NmeaLines(d)
            port = d.http_port
            t = time.time()
            base = dpt_after(dpt, t - SETTLE_S + 1.0)  # the first readings once the position is in
            tol1 = h.imo_tolerance_m(expected_dpt(P1))
            for v in base:
                self.assertAlmostEqual(v, expected_dpt(P1), delta=tol1)

            # Refusals change nothing: a bad value, an unknown fault, an unknown key, no token.
            for body, why in (({"fault": "depth_offset", "args": {"offset_m": "deep"}}, "/offset_m"),
                              ({"fault": "depth_offset", "args": {"offset_m": 500}}, "/offset_m"),
                              ({"fault": "sinking"}, "unknown fault"),
                              ({"fault": "lost_bottom", "args": {"on": True}, "when": 3}, "/when")):
                st, j = post(port, body)
                self.assertEqual(st, 400, j)
                self.assertIn(why, j["error"])
            st, j = post(open_port, {"fault": "lost_bottom", "args": {"on": True}})
            self.assertEqual(st, 403, j)
            self.assertEqual(d.state()["faults"]["active"], "")

            # Offset: every depth 7.5 m deeper (the token opens the non-loopback server).
            t = time.time()
            st, j = post(open_port, {"fault": "depth_offset", "args": {"offset_m": 7.5}}, TOKEN)
            self.assertEqual((st, j["active"]), (200, "depth_offset"), j)
            for v in dpt_after(dpt, t):
                self.assertAlmostEqual(v, expected_dpt(P1) + 7.5, delta=tol1)
            self.assertEqual(d.state()["faults"]["depth_offset_m"], 7.5)

            # Frozen: the depth holds while the ship moves to 14 m deeper water.
            post(port, {"fault": "depth_offset", "args": {"offset_m": 0}})
            time.sleep(1.0)  # a ping without the offset, so the freeze takes an unfaulted depth
            st, j = post(port, {"fault": "frozen_depth", "args": {"on": True}})
            self.assertEqual(st, 200, j)
            frozen = j["frozen_depth_below_transducer_m"]
            self.assertAlmostEqual(frozen, expected_dpt(P1), delta=tol1)
            t = time.time()
            feed.pos = P2
            for v in dpt_after(dpt, t + 1.0, n=2):
                self.assertAlmostEqual(v, frozen, delta=0.005)   # DPT prints 2 decimals
            post(port, {"fault": "frozen_depth", "args": {"on": False}})
            t = time.time()
            tol2 = h.imo_tolerance_m(expected_dpt(P2))
            for v in dpt_after(dpt, t):
                self.assertAlmostEqual(v, expected_dpt(P2), delta=tol2)

            # Lost bottom: the depth field is empty; spikes: every ping (probability 1) 4 m shallower.
            t = time.time()
            post(port, {"fault": "lost_bottom", "args": {"on": True}})
            self.assertEqual(dpt_after(dpt, t), [None])
            self.assertEqual(d.state()["sounding"]["no_depth"], "no_bottom")
            post(port, {"fault": "lost_bottom", "args": {"on": False}})
            t = time.time()
            st, j = post(port, {"fault": "depth_spikes", "args": {"probability": 1.0, "size_m": 4.0}})
            self.assertEqual(st, 200, j)
            for v in dpt_after(dpt, t):
                self.assertAlmostEqual(v, expected_dpt(P2) - 4.0, delta=tol2)
            self.assertGreater(d.state()["faults"]["spikes"], 0)

            # The bus's faults through the same code: transducer failure stops transmission.
            st, j = post(port, {"fault": "transducer_failure", "args": {"failed": True}})
            self.assertEqual(st, 200, j)
            self.assertFalse(json.loads(d.http_get("/api/settings"))["ping_enabled"])
            time.sleep(1.2)  # a logbook second with it
            st, j = post(port, {"fault": "clear"})
            self.assertEqual((st, j["active"]), (200, ""), j)
            self.assertTrue(json.loads(d.http_get("/api/settings"))["ping_enabled"])
            self.assertEqual(json.loads(d.http_get("/api/faults"))["active"], "")
            time.sleep(1.2)   # one more logbook second after the last change
            feed.stop()

        # The logbook (flushed on SIGTERM): each fault shows in the seconds it was in force.
        db = sqlite3.connect(logbook)
        faults = [r[0] for r in db.execute("SELECT faults FROM logbook WHERE ship_id = '0' ORDER BY t_s")]
        db.close()
        for name in ("depth_offset", "frozen_depth", "lost_bottom", "depth_spikes", "transducer_failure"):
            self.assertTrue(any(name in f.split("+") for f in faults), (name, sorted(set(faults))))
        self.assertEqual(faults[-1], "")


if __name__ == "__main__":
    unittest.main()
