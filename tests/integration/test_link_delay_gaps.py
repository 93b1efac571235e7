"""Issue 10, the link: a ship's stream over UDP, every sentence TAG-timed by the ship, arriving 2 s
late, reordered within windows, partly duplicated, with stragglers 3 s late, and cut by an 8 s
outage after which the held-back data arrives in one burst. Where data existed the daemon's state
is the clean input's (a zigzag track, so a lost or misplaced sample shows), its input clock never
steps back; during the outage /api/state says how old the newest input is and that it is a gap, the
echogram's pings are blank and flagged, and the logbook's rows are marked; nothing crashes."""

import json
import math
import os
import random
import sqlite3
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402

DELAY_S = 2.0
STEP_S = 0.5
GAP_AFTER_S = 3.0                     # the scene's inputs.gap_after_s
LIVE1_S, OUTAGE_S, LIVE2_S = 10.0, 8.0, 8.0
BASE = h.to_geo(-3000.0, -3000.0)


def tag(c_ms):
    body = "c:%d" % c_ms
    return "\\%s*%02X\\" % (body, h.nmea_checksum(body))


def on_grid(v):
    """v on GGA's grid (1e-5 minute), so what is sent is exactly what the track says."""
    a = abs(v)
    d = int(a)
    return math.copysign(d + round((a - d) * 60.0, 5) / 60.0, v)


def clean_position(k):
    """Sample k of the clean track: east at a steady pace, north zigzagging by 1.1 m."""
    return (on_grid(BASE[0] + (1e-5 if k % 2 else 0.0)), on_grid(BASE[1] + 2e-5 * k))


def clean_at(ts0, t):
    """The clean track's position at ship time t: linear between samples, held past the ends."""
    x = (t - ts0) / STEP_S
    k = math.floor(x)
    f = x - k
    a, b = clean_position(k), clean_position(k + 1)
    return (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f)


class Pings(threading.Thread):
    def __init__(self, sock):
        super().__init__(daemon=True)
        self.reader, self.infos, self.stop = pp.Reader(sock), [], False

    def run(self):
        while not self.stop:
            try:
                msg_id, _, _, payload = self.reader.next_of({pp.PING_INFO}, timeout=1.0)
            except TimeoutError:
                continue
            except (OSError, ConnectionError):
                return
            self.infos.append((time.time(), pp.ping_info(payload)))


class LinkTest(unittest.TestCase):
    def test_delayed_reordered_duplicated_and_cut(self):
        tmp = tempfile.mkdtemp(prefix="echotwin_link_")
        scene = os.path.join(tmp, "scene.json")
        with open(scene, "w") as f:
            json.dump({"schema": "echotwin.scene/1", "name": "link test",
                       "charts": [{"kind": "builtin"}], "inputs": {"gap_after_s": GAP_AFTER_S}}, f)
        logbook = os.path.join(tmp, "logbook.sqlite")
        rng = random.Random(10)
        with h.Daemon("--logbook", logbook, scene=scene) as d:
            pings = Pings(d.connect_echogram())
            pings.start()
            w0 = math.floor(time.time()) + 1.0
            ts0 = w0 - DELAY_S + 0.25          # ship time of sample 0 (the ship's clock is the shore's)
            gap_from = w0 + LIVE1_S
            gap_to = gap_from + OUTAGE_S
            n = int((LIVE1_S + OUTAGE_S + LIVE2_S) / STEP_S)

            def datagram(k):
                c = tag(int(round((ts0 + k * STEP_S) * 1000)))
                lat, lon = clean_position(k)
                return (c + h.gga(lat, lon).rstrip("\r\n") + "\r\n" + c + h.hdt((10.0 * k) % 360).rstrip("\r\n") + "\r\n")

            # The degraded schedule: (wall time to send, sample). Sample k is due DELAY_S after its
            # ship time; within each window of 4 the order is shuffled; every third is sent twice;
            # every seventh once more 3 s late; nothing goes out during the outage, and what fell in
            # it goes out at its end in one burst, in order.
            slots = [w0 + 0.25 + k * STEP_S for k in range(n)]
            order = list(range(n))
            for i in range(0, n - 3, 4):
                window = order[i:i + 4]
                rng.shuffle(window)
                order[i:i + 4] = window
            plan = []
            for slot, k in zip(slots, order):
                plan.append((slot, k))
                if k % 3 == 0:
                    plan.append((slot + 0.01, k))
                if k % 7 == 0:
                    plan.append((slot + 3.0, k))
            plan = [(gap_to + 0.001 * k if gap_from <= w < gap_to else w, k) for w, k in plan]
            plan.sort()
            last_before_gap = max(w for w, k in plan if w < gap_from)

            polls = []
            i = 0
            while i < len(plan):
                now = time.time()
                while i < len(plan) and plan[i][0] <= now:
                    d.send(datagram(plan[i][1]))
                    i += 1
                polls.append((time.time(), d.state()))
                time.sleep(0.1)
            time.sleep(0.6)
            final = d.state()
            metrics = d.metrics()
            self.assertTrue(d.alive())
            pings.stop = True

        # Where data existed: the position is the clean track's at the state's time (held at the
        # newest sample past it), and the input clock never goes back.
        live = [(w, s) for w, s in polls
                if (w0 + 3 <= w < gap_from) or (gap_to + 1.0 <= w <= plan[-1][0])]
        self.assertGreater(len(live), 60)
        prev = None
        for w, s in live:
            segment = 0 if w < gap_from else 1
            self.assertFalse(s["input_gap"], s)
            # Sent every half second; a loaded machine may stall the sender, never up to a gap.
            self.assertLess(s["input_age_s"], GAP_AFTER_S - 0.5, (w - w0, s))
            # 2 s late, give or take the shuffle (a sample goes out up to 3 slots early or late).
            self.assertGreater(s["input_lag_s"], DELAY_S - 3 * STEP_S - 0.2, s)
            self.assertLess(s["input_lag_s"], DELAY_S + 3 * STEP_S + 1.0, s)
            newest = s["input_t_s"] - s["position_age_s"]
            k = (newest - ts0) / STEP_S
            self.assertAlmostEqual(k, round(k), delta=1e-3, msg=s)
            lat, lon = clean_at(ts0, min(s["input_t_s"], newest))
            self.assertAlmostEqual(s["lat_deg"], lat, delta=1e-9, msg=(w - w0, s))
            self.assertAlmostEqual(s["lon_deg"], lon, delta=1e-9, msg=(w - w0, s))
            if prev is not None and prev[0] == segment:
                # A straggler 3 s late must not pull the ping clock back (only a slow drift may).
                self.assertGreaterEqual(s["input_t_s"], prev[1] - 0.3, (w - w0, s))
            prev = (segment, s["input_t_s"])
        self.assertAlmostEqual(final["lat_deg"], clean_position(n - 1)[0], delta=1e-9)
        self.assertAlmostEqual(final["lon_deg"], clean_position(n - 1)[1], delta=1e-9)
        est = final["input"]["estimator"]
        self.assertGreater(est["reordered"], 0, est)
        self.assertGreater(est["duplicates"], 0, est)
        self.assertGreater(est["late_sentences"], 0, est)

        # The outage: a gap, with the right age of the newest input, and no depth.
        outage = [(w, s) for w, s in polls if gap_from + GAP_AFTER_S + 0.5 <= w < gap_to - 0.1]
        self.assertGreater(len(outage), 10)
        for w, s in outage:
            self.assertTrue(s["input_gap"], s)
            self.assertAlmostEqual(s["input_age_s"], w - last_before_gap, delta=0.5, msg=s)
            self.assertIsNone(s["sounding"]["depth_below_transducer_m"], s)
        self.assertEqual(metrics["echotwin_input_gaps_total"], 1)

        # The echogram: pings keep their schedule through the gap, blank and flagged there only.
        infos = pings.infos
        numbers = [p["ping_number"] for _, p in infos]
        self.assertEqual(numbers, sorted(set(numbers)))
        flagged = [(w, p) for w, p in infos if p["flags"] & 16]
        self.assertGreater(len(flagged), 5)
        for w, p in flagged:
            self.assertGreater(w, gap_from + GAP_AFTER_S - 0.3, w - w0)
            self.assertLess(w, gap_to + 1.5, w - w0)
            self.assertEqual(p["flags"] & 1, 0, p)
        unflagged_live = [p for w, p in infos if w0 + 3 <= w < gap_from or gap_to + 1.5 <= w]
        self.assertGreater(len(unflagged_live), 20)
        for p in unflagged_live:
            self.assertEqual(p["flags"] & 16, 0, p)
            self.assertEqual(p["flags"] & 1, 1, p)

        # The logbook marks the gap's seconds; the live seconds around it are not marked.
        db = sqlite3.connect(logbook)
        rows = db.execute("SELECT t_s, depth_below_transducer_m, input_age_s, input_gap FROM logbook ORDER BY t_s").fetchall()
        db.close()
        in_gap = [r for r in rows if gap_from + GAP_AFTER_S + 1 <= r[0] < gap_to - 1]
        around = [r for r in rows if w0 + 3 <= r[0] < gap_from - 1 or gap_to + 2 <= r[0] < plan[-1][0] - 1]
        self.assertGreaterEqual(len(in_gap), 2, rows)
        self.assertGreater(len(around), 8, rows)
        for r in in_gap:
            self.assertEqual(r[3], 1, r)
            self.assertIsNone(r[1], r)
            self.assertGreater(r[2], GAP_AFTER_S, r)
        for r in around:
            self.assertEqual(r[3], 0, r)
            self.assertIsNotNone(r[1], r)


if __name__ == "__main__":
    unittest.main()
