"""The live daemon over its sockets: a noisy ship with 3000 m of water under it on the 800 m scale at
200 kHz (the bottom beyond the range and out of the sounder's reach: the noise after TVG fills the late
samples, above the display threshold)
the depth is empty in DPT and DBT and the state says no_bottom from bottom detection, ping after ping;
the same daemon's scene over 60 m of water reports the depth within IMO's accuracy. Real binaries,
127.0.0.1, bounded in time."""

import json
import os
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
import echotwin_harness as h  # noqa: E402

DRAFT_M = 2.5


def scene_file(tmp, depth_m, name):
    path = os.path.join(tmp, name + ".json")
    with open(path, "w") as f:
        json.dump({"schema": "echotwin.scene/1", "name": name,
                   "transducer": {"draft_m": DRAFT_M, "frequencies_hz": [50000, 200000]},
                   "charts": [{"kind": "route_depths", "sediment": "medium-sand", "corridor_half_width_m": 5000,
                               "points": [[50.1, -10.12, depth_m], [50.1, -10.08, depth_m]]}],
                   # A noisy ship (self-noise 60 dB re 1 uPa^2/Hz, 20 dB over the default): the
                   # TVG-lifted noise then lies above the detector's display threshold, so only the
                   # noise-relative criterion keeps it from being taken for the bottom.
                   "phenomena": {"noise": {"self_noise_db": 60}},
                   "device": {"range_m": 800, "frequency_mode": "high", "output_interval_s": 0.2}}, f)
    return path


class DaemonNoBottom(unittest.TestCase):
    def setUp(self):
        if not os.path.exists(os.path.join(h.BIN, "echotwind")):
            print("skipped: echotwind is not built")
            sys.exit(77)

    def run_daemon(self, depth_m, name):
        """DPT/DBT lines with the state's sounding, from 0.3 s after the state first shows a detector's
        result (so no line of the chart-only start is counted) until eight pings have been detected on: more
        than the detector's lost_after_pings (5), so a detector that took noise for the bottom once and
        then lost it would take it again inside the window."""
        pos = (50.1, -10.10)
        with tempfile.TemporaryDirectory() as tmp, h.Daemon(scene=scene_file(tmp, depth_m, name)) as d:
            reader = d.connect_nmea()
            sent, since = 0.0, None
            ping_times = set()
            out = []
            # 800 m scale: a ping each 2 x 800 / 1500 + 0.05 = 1.12 s.
            deadline = time.time() + 20.0
            while time.time() < deadline and len(ping_times) < 8:
                if time.time() - sent > 0.5:
                    d.send(h.gga(*pos) + h.hdt(90.0))
                    sent = time.time()
                line = h.read_until(reader, lambda l: l.startswith("$SDDPT") or l.startswith("$SDDBT"))
                self.assertTrue(h.checksum_ok(line), line)
                snd = d.state()["sounding"]
                if snd.get("detected"):
                    ping_times.add(snd["t_s"])
                    since = since or time.time()
                if since and time.time() - since > 0.3:
                    out.append((line.strip(), snd))
            self.assertGreaterEqual(len(ping_times), 8, "the daemon did not ping on the 800 m scale")
            return out

    def test_out_of_reach_bottom_gives_empty_dpt_and_no_bottom(self):
        lines = self.run_daemon(3000.0, "deep")
        seen = lines
        self.assertGreater(len(seen), 5, lines[-3:])
        for line, snd in seen:
            self.assertIsNone(snd["depth_below_transducer_m"], snd)
            self.assertEqual(snd["no_depth"], "no_bottom", snd)
            body = line.split("*")[0]
            if body.startswith("$SDDPT"):
                self.assertEqual(body.split(",")[1], "", line)  # empty, never a depth in the noise
            else:
                self.assertEqual(body, "$SDDBT,,f,,M,,F", line)

    def test_reachable_bottom_gives_the_depth(self):
        # 60 m of water, 57.5 m under the transducer, on the same 800 m scale at 200 kHz: the depth is
        # reported within IMO's +-2.5 % (MSC.74(69) Annex 4; the daemon measures at 1500 m/s in water
        # of about 1490 m/s, 0.7 % deeper, inside it).
        lines = self.run_daemon(60.0, "shallow")
        depths = [float(l.split(",")[1]) for l, s in lines if l.startswith("$SDDPT") and l.split(",")[1]]
        self.assertGreater(len(depths), 3, lines[-3:])
        for d in depths[1:]:
            self.assertAlmostEqual(d, 60.0 - DRAFT_M, delta=0.025 * (60.0 - DRAFT_M))


if __name__ == "__main__":
    unittest.main()
