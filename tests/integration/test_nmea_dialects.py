"""Dialects and kinds that must not cost a bridge its position (issue 17), through `echotwin nmea
decode|state` and the daemon:
- Bridge Command 5.10.1's damaged time (`$GPRMC,.00,A,...`, `$GPGGA,.00,...`; fixed in 5.10.3)
  keeps the position, marks the time unusable and is counted as such (not as bad_field);
- RPM, RSA, VDM: known, nothing for a sounder: ignored, not rejected;
- DTM: decoded; a datum other than WGS 84 is a warning in `nmea decode`, `nmea state` and
  /api/state, cleared when a DTM says W84 again."""

import json
import os
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

ECHOTWIN = os.path.join(h.BIN, "echotwin")
# 50 deg 00.7200' N, 10 deg 00.3000' W in Bridge Command's ddmm.mmm.
LAT, LON = 50.0 + 0.72 / 60.0, -(10.0 + 0.3 / 60.0)
RMC_500 = h.sentence("GPRMC,.00,A,5000.7200,N,01000.3000,W,0.0,91.5,20240101,,,A,S")  # at rest: no dead reckoning
GGA_500 = h.sentence("GPGGA,.00,5000.7200,N,01000.3000,W,1,12,0.0,0.0,M,0.0,M,,")
IGNORED = [h.sentence("IIRPM,S,1,72.0,100,A"), h.sentence("IIRSA,-3.5,A,,V"),
           "!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*%02X\r\n" % h.nmea_checksum("AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0")]
DTM_W72 = h.sentence("GPDTM,W72,,0.0,N,0.0,E,0.0,W84")
DTM_W84 = h.sentence("GPDTM,W84,,0.0,N,0.0,E,0.0,W84")


def cli(*args, stdin):
    p = subprocess.run([ECHOTWIN, "nmea"] + list(args), input=stdin, capture_output=True, text=True, timeout=30)
    if p.returncode != 0:
        raise AssertionError("echotwin nmea %s: %d %s" % (" ".join(args), p.returncode, p.stderr))
    return [json.loads(l) for l in p.stdout.splitlines()]


class Dialects(unittest.TestCase):
    def test_decode(self):
        out = cli("decode", stdin="".join([RMC_500, GGA_500] + IGNORED + [DTM_W72]))
        rmc, gga, rpm, rsa, vdm, dtm = out
        for d in (rmc, gga):
            self.assertTrue(d["ok"], d)
            self.assertTrue(d["time_unusable"], d)
            self.assertIsNone(d["fields"]["utc_time_of_day_s"])
            self.assertAlmostEqual(d["fields"]["lat_deg"], LAT, places=9)
            self.assertAlmostEqual(d["fields"]["lon_deg"], LON, places=9)
        for d, kind in ((rpm, "RPM"), (rsa, "RSA"), (vdm, "VDM")):
            self.assertEqual((d["ok"], d["sentence"], d.get("ignored")), (True, kind, True), d)
        self.assertEqual(dtm["sentence"], "DTM")
        self.assertEqual(dtm["fields"]["local_datum"], "W72")
        self.assertFalse(dtm["fields"]["wgs84"])
        self.assertIn("not WGS 84", dtm["warning"])

    def test_state_summary(self):
        out = cli("state", stdin="".join([DTM_W72, RMC_500, GGA_500] + IGNORED))
        st, summary = out[0], out[1]["summary"]
        self.assertAlmostEqual(st["lat_deg"], LAT, places=9)
        self.assertEqual(summary["accepted"], 3)
        self.assertEqual(summary["time_unusable"], 2)
        self.assertEqual(summary["ignored"], {"RPM": 1, "RSA": 1, "VDM": 1})
        self.assertEqual(summary["rejected"], {})
        self.assertEqual(summary["datum"]["local_datum"], "W72")
        self.assertEqual(len(summary["warnings"]), 1)

    def test_kinds_lists_the_registry(self):
        p = subprocess.run([ECHOTWIN, "nmea", "kinds"], capture_output=True, text=True, timeout=30)
        self.assertEqual(p.returncode, 0, p.stderr)
        rows = {r["name"]: r for r in json.loads(p.stdout)}
        self.assertFalse(rows["DTM"]["ignored"])
        self.assertTrue(rows["RPM"]["ignored"])
        self.assertEqual(rows["DBK"]["decoded_as"], "DBT_DBS_DBK")

    def test_daemon(self):
        with h.Daemon() as d:
            # Only the damaged-time dialect carries a position: it must arrive.
            for _ in range(3):
                for s in [RMC_500, GGA_500, h.hdt(91.0)] + IGNORED:
                    d.send(s)
                time.sleep(0.2)
            st = d.wait_for(lambda s: s["lat_deg"] is not None and s["input"]["ignored"] == 9, what="the position")
            self.assertAlmostEqual(st["lat_deg"], LAT, places=7)
            self.assertAlmostEqual(st["lon_deg"], LON, places=7)
            self.assertEqual(st["input"]["time_unusable"], 6)
            self.assertEqual(st["input"]["rejected"]["bad_field"], 0)
            self.assertEqual(st["input"]["ignored_by_kind"], {"RPM": 3, "RSA": 3, "VDM": 3})
            self.assertEqual(sum(st["input"]["rejected"].values()), 0)
            m = d.metrics()
            self.assertEqual(m["echotwin_input_time_unusable_total"], 6)
            self.assertEqual(m["echotwin_input_sentences_ignored_total"], 9)
            # The position keeps the input alive: no ALR 002 while it comes.
            time.sleep(1.0)
            d.send(RMC_500)
            self.assertFalse(d.state()["alarms"]["input_lost"]["active"])

            # A local datum is said, never mixed in silently; W84 clears it.
            self.assertEqual(d.state()["warnings"], [])
            d.send(DTM_W72)
            d.send(RMC_500)
            st = d.wait_for(lambda s: s["warnings"], what="the datum warning")
            self.assertIn("W72", st["warnings"][0])
            self.assertFalse(st["input"]["datum"]["wgs84"])
            d.wait_for(lambda s: s["input"]["datum"]["positions_off_wgs84"] >= 1, what="positions on W72 counted")
            d.send(DTM_W84)
            st = d.wait_for(lambda s: not s["warnings"], what="the warning cleared by DTM W84")
            self.assertTrue(st["input"]["datum"]["wgs84"])


if __name__ == "__main__":
    unittest.main()
