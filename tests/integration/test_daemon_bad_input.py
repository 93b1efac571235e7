"""Issue 2: bad datagrams change nothing, are counted per reason, and the daemon keeps serving."""

import os
import random
import unittest

import echotwin_harness as h


class BadInput(unittest.TestCase):
    def test_bad_datagrams_are_counted_and_dropped(self):
        lat, lon = h.to_geo(-2000, -2000)
        with h.Daemon() as d:
            d.send(h.gga(lat, lon) + h.hdt(45.0))
            before = d.wait_for(lambda s: s["input"]["accepted"] == 2, what="good input")

            good = h.gga(*h.to_geo(1000, 1000))
            bad_checksum = good[:-4] + ("00" if good[-4:-2] != "00" else "11") + "\r\n"
            truncated = good[:25]
            rng = random.Random(3)
            binary = bytes(rng.randrange(256) for _ in range(2000))
            for dgram in (bad_checksum, truncated, binary, b""):
                d.send(dgram)
            after = d.wait_for(lambda s: s["input"]["datagrams"] == before["input"]["datagrams"] + 4,
                               what="the four bad datagrams")

            # Nothing changed: same position and heading, nothing more accepted.
            for key in ("lat_deg", "lon_deg", "heading_deg"):
                self.assertEqual(after[key], before[key])
            self.assertEqual(after["input"]["accepted"], 2)
            rej = after["input"]["rejected"]
            self.assertEqual(rej["bad_checksum"], 1)
            self.assertEqual(rej["missing_checksum"], 1)  # the truncated sentence lost its '*hh'
            self.assertEqual(rej["empty"], 1)
            self.assertGreaterEqual(rej["too_long"] + rej["bad_framing"], 1)  # the binary blob
            m = d.metrics()
            self.assertEqual(m['echotwin_input_rejected_total{reason="bad_checksum"}'], 1)

            # Still serving: a good sentence is accepted and the output carries its depth.
            new_lat, new_lon = h.to_geo(1000, -1000)
            d.send(h.gga(new_lat, new_lon))
            d.wait_for(lambda s: s["input"]["accepted"] == 3 and abs(s["lat_deg"] - new_lat) < 1e-6)
            reader = d.connect_nmea()
            line = h.read_until(reader, lambda l: l.startswith("$SDDPT"))
            self.assertTrue(h.checksum_ok(line))
            self.assertTrue(d.alive())

    def test_many_garbage_datagrams(self):
        rng = random.Random(11)
        with h.Daemon() as d:
            n = 3000
            for i in range(n):
                size = rng.choice([0, 1, 10, 81, 82, 83, 500, 1500])
                d.send(bytes(rng.randrange(256) for _ in range(size)) if i % 2 else os.urandom(size))
            s = d.wait_for(lambda s: s["input"]["datagrams"] >= n * 0.95, timeout=20, what="garbage counted")
            self.assertEqual(s["input"]["accepted"], 0)
            self.assertIsNone(s["lat_deg"])
            self.assertTrue(d.alive())


if __name__ == "__main__":
    unittest.main()
