"""Issue 2: a bridge simulator's datagrams in, depth sentences out, over real sockets on 127.0.0.1."""

import time
import unittest

import echotwin_harness as h


class EndToEnd(unittest.TestCase):
    def test_dpt_is_chart_depth_minus_draft(self):
        # Within IMO accuracy (echotwin_harness.imo_tolerance_m): the depth is detected on the echo.
        # Points on the slope, in the channel and near the shoal.
        points = [h.to_geo(-3000, -3000), h.to_geo(-600, 200), h.to_geo(700, 500), h.to_geo(2500, -1000)]
        with h.Daemon() as d:
            for lat, lon in points:
                d.send(h.gga(lat, lon) + h.hdt(90.0))
                d.wait_for(lambda s: s["lat_deg"] is not None and abs(s["lat_deg"] - lat) < 1e-6
                           and abs(s["lon_deg"] - lon) < 1e-6, what="position %f %f" % (lat, lon))
                # The ping that was running when the position came may still finish with the old
                # one; the next starts after it. Under staggered transmissions a new bottom counts
                # once a second ping puts it in the same place (core/detection): so three pings
                # from now, the sounding is this position's, confirmed.
                d.wait_pings(d.pings() + 3, what="two pings at %f %f" % (lat, lon))
                expected = h.builtin_depth_m(lat, lon) - h.DEFAULT_DRAFT_M
                # A client that connects now hears only output ticks from now on: the first DPT
                # carries that sounding.
                reader = d.connect_nmea()
                line = h.read_until(reader, lambda l: l.startswith("$SDDPT"))
                self.assertTrue(h.checksum_ok(line), line)
                fields = line.strip().split("*")[0].split(",")
                self.assertNotEqual(fields[1], "", line)
                self.assertAlmostEqual(float(fields[1]), expected, delta=h.imo_tolerance_m(expected), msg=line)
                # Keel reference: offset is minus (keel - transducer) draft.
                self.assertAlmostEqual(float(fields[2]), -(h.DEFAULT_KEEL_M - h.DEFAULT_DRAFT_M), delta=0.005)
                dbt = h.read_until(reader, lambda l: l.startswith("$SDDBT"))
                self.assertTrue(h.checksum_ok(dbt), dbt)
                self.assertAlmostEqual(float(dbt.split(",")[3]), expected, delta=h.imo_tolerance_m(expected), msg=dbt)
                reader.close()
            state = d.state()
            self.assertEqual(state["heading_deg"], 90.0)
            self.assertEqual(state["input"]["accepted"], 2 * len(points))

    def test_no_position_gives_empty_depth_fields(self):
        with h.Daemon() as d:
            reader = d.connect_nmea()
            line = h.read_until(reader, lambda l: l.startswith("$SDDPT"))
            self.assertTrue(h.checksum_ok(line))
            self.assertEqual(line.split(",")[1], "")
            dbt = h.read_until(reader, lambda l: l.startswith("$SDDBT"))
            self.assertEqual(dbt.strip().split("*")[0], "$SDDBT,,f,,M,,F")
            # The first output tick may come before the first ping: the reason is the ping's.
            d.wait_pings(1, what="the first ping")
            self.assertEqual(d.state()["sounding"]["no_depth"], "no_position")

    def test_output_is_once_per_second_to_every_client(self):
        with h.Daemon() as d:
            readers = [d.connect_nmea() for _ in range(3)]
            d.send(h.gga(*h.to_geo(0, -3000)))
            times = []
            for _ in range(3):
                h.read_until(readers[0], lambda l: l.startswith("$SDDPT"))
                times.append(time.time())
            gaps = [b - a for a, b in zip(times, times[1:])]
            for g in gaps:
                self.assertGreater(g, 0.7)
                self.assertLess(g, 1.3)
            for r in readers[1:]:
                self.assertTrue(h.checksum_ok(h.read_until(r, lambda l: l.startswith("$SDDBT"))))
            m = d.metrics()
            self.assertEqual(m['echotwin_clients{kind="nmea"}'], 3)


if __name__ == "__main__":
    unittest.main()
