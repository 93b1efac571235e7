"""Issue 5: the daemon on a scene using the S-57 cell ZZ5ECHO1, fed a route across the 5 m and 10 m
contours and over the shoal, outputs DPT depths that step through the bands in order and read
shallower over the shoal. Real binaries, 127.0.0.1 only, bounded in time."""

import json
import os
import subprocess
import tempfile
import time
import unittest

import echotwin_harness as h

SCENE = os.path.join(h.TESTS, "..", "scenes", "charts_s57.json")
DRAFT_M = 0.5  # transducer draft in that scene; the tide there is 0 m


def band_of(chart_depth_m):
    """The DEPARE band a chart depth reads as, with 0.2 m margins so values on a contour are skipped."""
    if chart_depth_m < 4.8:
        return "0-5"
    if 5.2 < chart_depth_m < 9.8:
        return "5-10"
    if chart_depth_m > 10.2:
        return "10-20"
    return None


class ChartDaemonS57(unittest.TestCase):
    def test_dpt_steps_through_the_bands_and_shoals_over_the_shoal(self):
        # West to east along 50.010 N: 0-5 m area, 5 m contour, 5-10 m, 10 m contour, 10-20 m,
        # the shoal's 10 m ring, then the 6-10 m shoal with its 6.4 m sounding at -9.9850.
        route = {"speed_kn": 40.0, "loop": False, "waypoints": [[50.0100, -9.9965], [50.0100, -9.9845]]}
        with tempfile.TemporaryDirectory() as tmp, h.Daemon(scene=SCENE) as d:
            route_path = os.path.join(tmp, "route.json")
            with open(route_path, "w") as f:
                json.dump(route, f)
            reader = d.connect_nmea()
            feed = subprocess.Popen([os.path.join(h.BIN, "echotwin"), "feed", "--route", route_path,
                                     "--to", "udp://127.0.0.1:%d" % d.udp_port, "--rate-hz", "5",
                                     "--speed-kn", "40"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            depths = []
            sediments = set()
            deadline = time.time() + 120
            try:
                while time.time() < deadline:
                    line = h.read_until(reader, lambda l: l.startswith("$SDDPT"))
                    self.assertTrue(h.checksum_ok(line), line)
                    field = line.split(",")[1]
                    if field:
                        depths.append(float(field) + DRAFT_M)
                    if len(depths) % 8 == 0:
                        sediments.add(d.state()["sounding"]["sediment"])
                    if feed.poll() is not None:
                        break
            finally:
                if feed.poll() is None:
                    feed.terminate()
                feed.wait(10)
            self.assertEqual(feed.returncode, 0, feed.stderr.read().decode(errors="replace"))
            sediments.add(d.state()["sounding"]["sediment"])
            self.assertTrue(d.alive())

        # The 860 m leg at 40 kn takes about 42 s: at one DPT per second, about 40 readings.
        self.assertGreater(len(depths), 35, depths)
        # The bands in the order sailed: 0-5, 5-10, 10-20, then the shoal reads 6-10 again.
        bands = [b for b in map(band_of, depths) if b]
        steps = [b for i, b in enumerate(bands) if i == 0 or b != bands[i - 1]]
        self.assertEqual(steps, ["0-5", "5-10", "10-20", "5-10"], depths)
        # Inside each band the depth stays in it (the cell's DRVAL1..DRVAL2), to DPT's 0.01 m.
        for x in depths:
            self.assertGreaterEqual(x, 0.0 - 0.01)
            self.assertLessEqual(x, 20.0 + 0.01)
        # Shallower over the shoal: after the deepest reading, the depth comes up to the shoal's
        # 6.4 m sounding (within the grid's few centimetres and the DPT's rounding).
        deepest = max(range(len(depths)), key=lambda i: depths[i])
        self.assertGreater(depths[deepest], 10.5)
        self.assertLess(min(depths[deepest:]), 6.6)
        self.assertGreaterEqual(min(depths[deepest:]), 6.0 - 0.01)  # never above the shoal's DRVAL1
        # Sediment from SBDARE: mud (silt) in the west, rock on the shoal.
        self.assertIn("silt", sediments)
        self.assertIn("rock", sediments)


if __name__ == "__main__":
    unittest.main()
