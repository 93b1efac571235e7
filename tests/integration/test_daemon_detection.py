"""Issue 7, "detection produces the sounding": the live daemon's depth is bottom detection on the echo,
so on the 20 m scale over 41 m of water (the bottom beyond the range) there is no bottom and the
depth fields are empty, while the chart has a depth there; back over 13 m of water the depth returns,
within IMO's +-0.5 m of the chart truth on that scale. Real binaries, 127.0.0.1, bounded in time."""

import json
import os
import tempfile
import time
import unittest

import echotwin_harness as h


class DaemonDetection(unittest.TestCase):
    def test_bottom_beyond_the_range_blanks_the_depth_and_it_returns(self):
        deep = h.to_geo(2500, -1000)
        shallow = h.to_geo(-3000, -3000)
        deep_m = h.builtin_depth_m(*deep) - h.DEFAULT_DRAFT_M
        shallow_m = h.builtin_depth_m(*shallow) - h.DEFAULT_DRAFT_M
        self.assertGreater(deep_m, 25.0)
        self.assertLess(shallow_m, 18.0)
        with tempfile.TemporaryDirectory() as tmp:
            scene = os.path.join(tmp, "scene20.json")
            with open(scene, "w") as f:
                json.dump({"schema": "echotwin.scene/1", "name": "20 m scale", "device": {"range_m": 20}}, f)
            with h.Daemon(scene=scene) as d:
                reader = d.connect_nmea()
                d.send(h.gga(*deep) + h.hdt(90.0))
                st = d.wait_for(lambda s: s["lat_deg"] is not None and abs(s["lat_deg"] - deep[0]) < 1e-6
                                and s["sounding"]["no_depth"] == "no_bottom", what="no bottom over 41 m")
                self.assertIsNone(st["sounding"]["depth_below_transducer_m"])
                self.assertTrue(st["sounding"]["detected"])
                sent = time.time()
                while True:
                    line = h.read_until(reader, lambda l: l.startswith("$SDDPT"))
                    if time.time() - sent > 1.05:
                        break
                self.assertTrue(h.checksum_ok(line), line)
                self.assertEqual(line.split(",")[1], "", line)  # empty, never the chart's number
                self.assertEqual(line.strip().split("*")[0].split(",")[3], "20", line)
                dbt = h.read_until(reader, lambda l: l.startswith("$SDDBT"))
                self.assertEqual(dbt.strip().split("*")[0], "$SDDBT,,f,,M,,F")

                d.send(h.gga(*shallow) + h.hdt(90.0))
                st = d.wait_for(lambda s: s["sounding"]["depth_below_transducer_m"] is not None,
                                what="the bottom again over 13 m")
                self.assertAlmostEqual(st["sounding"]["depth_below_transducer_m"], shallow_m,
                                       delta=h.imo_tolerance_m(shallow_m, 20.0))
                line = h.read_until(reader, lambda l: l.startswith("$SDDPT,") and not l.startswith("$SDDPT,,"))
                self.assertAlmostEqual(float(line.split(",")[1]), shallow_m, delta=h.imo_tolerance_m(shallow_m, 20.0))


if __name__ == "__main__":
    unittest.main()
