"""Issue 10, real versus twin: a ship's stream over UDP whose own sounder (DPT) follows the chart,
then reads 3 m shallower over a shoal the chart lacks, then follows the chart again. The residual
(real - twin) follows; the chart-discrepancy alarm rises only after its persistence and clears after
the ship leaves the shoal; residual and alarm show over NMEA (ALR 003), /api/state, /metrics, the
console WebSocket and the logbook (read with Python's sqlite3 on the file)."""

import json
import math
import os
import sqlite3
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
from test_console_ws import Ws  # noqa: E402

REAL_DRAFT_M = 3.0     # the real sounder's transducer, deeper than the twin's 2.5 m (scene)
RAISE_AFTER_S = 4.0
CLEAR_AFTER_S = 3.0
STEP_S = 0.5           # one datagram per half second of ship time, sent in real time
AGREE_S, SHOAL_S, AFTER_S = 8.0, 12.0, 12.0


def tag(c_ms):
    body = "c:%d" % c_ms
    return "\\%s*%02X\\" % (body, h.nmea_checksum(body))


def track(k):
    """Ship position at step k: the flat west of the builtin world, heading north slowly."""
    return h.to_geo(-3000.0, -3000.0 + 2.5 * k)


class NmeaLines(threading.Thread):
    """Reads the NMEA TCP output into a list, with the wall time of each line."""

    def __init__(self, reader):
        super().__init__(daemon=True)
        self.reader, self.lines, self.stop = reader, [], False

    def run(self):
        while not self.stop:
            try:
                line = self.reader.readline()
            except (OSError, ValueError):  # closed when the daemon stops
                return
            if not line:
                return
            self.lines.append((time.time(), line.strip()))


class TwinTest(unittest.TestCase):
    def test_real_versus_twin(self):
        tmp = tempfile.mkdtemp(prefix="echotwin_twin_")
        logbook = os.path.join(tmp, "logbook.sqlite")
        config = os.path.join(tmp, "daemon.json")
        with open(config, "w") as f:
            json.dump({"schema": "echotwin.daemon/1",
                       "ships": [{"twin": {"real_transducer_draft_m": REAL_DRAFT_M, "threshold_m": 1.0,
                                           "raise_after_s": RAISE_AFTER_S, "clear_below_m": 0.5,
                                           "clear_after_s": CLEAR_AFTER_S}}]}, f)
        polls = []
        with h.Daemon("--config", config, "--logbook", logbook) as d:
            nmea = NmeaLines(d.connect_nmea())
            nmea.start()
            ws = Ws(d.http_port)
            t0 = math.floor(time.time()) + 0.25     # ship time = wall time (a link without delay)
            shoal_from, shoal_to = t0 + AGREE_S, t0 + AGREE_S + SHOAL_S
            n = int((AGREE_S + SHOAL_S + AFTER_S) / STEP_S)
            expected = {}
            for k in range(n):
                t = t0 + k * STEP_S
                while time.time() < t:
                    time.sleep(0.01)
                lat, lon = track(k)
                chart = h.builtin_depth_m(lat, lon)
                real_below_surface = chart - (3.0 if shoal_from <= t < shoal_to else 0.0)
                expected[round(t, 2)] = (chart, real_below_surface)
                # The real sounder reports below its transducer, offset in the keel form (-0.5 m):
                # only the configured real draft (3.0 m, not the twin's 2.5 m) reconciles it.
                dpt = h.sentence("SDDPT,%.2f,-0.50,50" % (real_below_surface - REAL_DRAFT_M))
                c = tag(int(round(t * 1000)))
                d.send(c + h.gga(lat, lon).rstrip("\r\n") + "\r\n" + c + h.hdt(0.0).rstrip("\r\n") + "\r\n" + c + dpt)
                s = d.state()
                polls.append((t, s))
            # The stream goes on agreeing until the alarm has cleared (bounded).
            st = d.wait_for(lambda s: not s["alarms"]["chart_discrepancy"]["active"], timeout=15,
                            what="chart discrepancy cleared")
            ws_state = ws.recv_json("state", timeout=5)
            metrics = d.metrics()
            ws.close()
        nmea.stop = True
        self.assertTrue(nmea.lines, "no NMEA output")

        # /api/state: the residual follows the real sounder, against the twin's depth of that time.
        agree = [s["twin"] for t, s in polls if t0 + 3 <= t < shoal_from and s["twin"]["residual_m"] is not None]
        shoal = [s["twin"] for t, s in polls
                 if shoal_from + 2 <= t < shoal_to and s["twin"]["t_s"] and s["twin"]["t_s"] >= shoal_from + 1]
        after = [s["twin"] for t, s in polls if t >= shoal_to + 3 and s["twin"]["t_s"] and s["twin"]["t_s"] >= shoal_to + 1]
        self.assertGreater(len(agree), 5, polls[-1][1]["twin"])
        self.assertGreater(len(shoal), 10)
        self.assertGreater(len(after), 10)
        for tw in agree + after:
            self.assertLess(abs(tw["residual_m"]), 0.3, tw)
        for tw in shoal:
            self.assertAlmostEqual(tw["residual_m"], -3.0, delta=0.3, msg=tw)
        for tw in agree + shoal + after:
            chart, real = expected[round(tw["t_s"], 2)]
            self.assertAlmostEqual(tw["real_depth_below_surface_m"], real, delta=0.011, msg=tw)
            self.assertAlmostEqual(tw["twin_depth_below_surface_m"], chart, delta=0.3, msg=tw)

        # The alarm: never before raise_after_s of ship time over the shoal; active over it; cleared.
        active = [(t, s) for t, s in polls if s["alarms"]["chart_discrepancy"]["active"]]
        self.assertTrue(active, "the chart-discrepancy alarm never rose")
        for t, s in active:
            self.assertGreaterEqual(s["twin"]["t_s"], shoal_from + RAISE_AFTER_S - 0.01, s["twin"])
        self.assertTrue(any(t < shoal_to for t, s in active))
        self.assertFalse(st["alarms"]["chart_discrepancy"]["active"])
        self.assertFalse(st["twin"]["discrepancy"])
        self.assertGreater(st["twin"]["pairs"], 30)

        # NMEA: ALR 003 raised (A) and later cleared (V), checksummed, with the alarm's ship time.
        alr = [(w, l) for w, l in nmea.lines if l.startswith("$SDALR") and ",003," in l]
        self.assertTrue(all(h.checksum_ok(l) for w, l in alr), alr)
        raised = [l for w, l in alr if ",003,A,V,CHART DISCREPANCY*" in l]
        cleared = [l for w, l in alr if ",003,V,V,CHART DISCREPANCY*" in l]
        self.assertTrue(raised, alr)
        self.assertTrue(cleared, alr)
        self.assertLess(alr.index(next(x for x in alr if x[1] == raised[0])),
                        alr.index(next(x for x in alr if x[1] == cleared[-1])))
        hhmmss = raised[0].split(",")[1]
        t_raise = int(hhmmss[0:2]) * 3600 + int(hhmmss[2:4]) * 60 + float(hhmmss[4:])
        # Raised by the pair raise_after_s into the shoal, announced at the next 1 s output tick.
        late_by = (t_raise - (shoal_from + RAISE_AFTER_S)) % 86400
        self.assertLess(late_by, 2.5, raised[0])

        # The console's state message carries the same.
        self.assertIn("twin", ws_state["state"])
        self.assertIn("chart_discrepancy", ws_state["alarms"])
        self.assertIn("residual_m", ws_state["state"]["twin"])
        self.assertGreater(metrics["echotwin_twin_pairs_total"], 30)
        self.assertEqual(metrics['echotwin_alarm_active{alarm="chart_discrepancy"}'], 0)

        # The logbook (the daemon flushed it on SIGTERM): real depth, residual and alarm per second.
        db = sqlite3.connect(logbook)
        rows = db.execute("SELECT t_s, real_depth_below_surface_m, twin_residual_m, chart_alarm, input_gap"
                          " FROM logbook WHERE ship_id = '0' ORDER BY t_s").fetchall()
        db.close()
        over = [r for r in rows if shoal_from + 2 <= r[0] < shoal_to - 1]
        before = [r for r in rows if t0 + 3 <= r[0] < shoal_from - 1]
        self.assertGreater(len(over), 5, rows)
        self.assertGreater(len(before), 3, rows)
        for r in over:
            self.assertIsNotNone(r[2], r)
            self.assertAlmostEqual(r[2], -3.0, delta=0.3, msg=r)
        for r in before:
            self.assertAlmostEqual(r[2], 0.0, delta=0.3, msg=r)
            self.assertEqual(r[3], 0, r)
        self.assertTrue(any(r[3] == 1 for r in over), over)
        self.assertEqual(rows[-1][3], 0, rows[-1])
        self.assertFalse(any(r[4] for r in rows if t0 + 1 <= r[0] < shoal_to), rows)


if __name__ == "__main__":
    unittest.main()
