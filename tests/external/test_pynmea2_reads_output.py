"""Issue 2: Debian's python3-nmea2 (pynmea2) reads the daemon's TCP output with check=True."""

import sys
import unittest

sys.path.insert(0, __import__("os").path.join(__import__("os").path.dirname(__file__), "..", "integration"))
import echotwin_harness as h  # noqa: E402

import pynmea2  # noqa: E402  (Debian python3-nmea2, only for /usr/bin/python3)


class Pynmea2(unittest.TestCase):
    def test_dpt_and_dbt_parse_with_consistent_units(self):
        lat, lon = h.to_geo(2000, -2500)
        expected = h.builtin_depth_m(lat, lon) - h.DEFAULT_DRAFT_M
        with h.Daemon() as d:
            reader = d.connect_nmea()
            d.send(h.gga(lat, lon))
            d.wait_for(lambda s: s["sounding"]["depth_below_transducer_m"] is not None
                       and abs(s["lat_deg"] - lat) < 1e-6, what="sounding at the position")
            dpt = dbt = None
            while dpt is None or dbt is None:
                # pynmea2 1.15 has no DBK decoder (reference/nmea-interfaces.md §0.5): read DPT/DBT.
                line = h.read_until(reader, lambda l: l.startswith(("$SDDPT", "$SDDBT"))).strip()
                msg = pynmea2.parse(line, check=True)
                if isinstance(msg, pynmea2.types.talker.DPT):
                    dpt = msg
                elif isinstance(msg, pynmea2.types.talker.DBT):
                    dbt = msg
                # Only count pairs from after the position arrived.
                if dpt is not None and dpt.depth in ("", None):
                    dpt = None
                if dbt is not None and dbt.depth_meters in ("", None):
                    dbt = None
            self.assertEqual(dpt.talker, "SD")
            self.assertAlmostEqual(float(dpt.depth), expected, delta=h.imo_tolerance_m(expected))
            self.assertAlmostEqual(float(dpt.offset), -(h.DEFAULT_KEEL_M - h.DEFAULT_DRAFT_M), delta=0.005)
            self.assertEqual(float(dpt.range), 50.0)
            m = float(dbt.depth_meters)
            self.assertAlmostEqual(m, expected, delta=h.imo_tolerance_m(expected))
            # Each unit is rounded to 0.01 on its own: both roundings add up.
            self.assertAlmostEqual(float(dbt.depth_feet) * 0.3048, m, delta=0.005 * 0.3048 + 0.005 + 1e-9)
            self.assertAlmostEqual(float(dbt.depth_fathoms) * 1.8288, m, delta=0.005 * 1.8288 + 0.005 + 1e-9)
            self.assertEqual(dbt.unit_feet, "f")
            self.assertEqual(dbt.unit_meters, "M")
            self.assertEqual(dbt.unit_fathoms, "F")

    def test_bad_checksum_is_refused_by_pynmea2(self):
        # Guards the test itself: check=True really checks.
        with self.assertRaises(pynmea2.ChecksumError):
            pynmea2.parse("$SDDPT,12.30,-0.70,50*00", check=True)


if __name__ == "__main__":
    unittest.main()
