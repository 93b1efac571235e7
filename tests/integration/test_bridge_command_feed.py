"""A Bridge Command-style feed on first contact (issue 17): Bridge Command sends its own model
depth ($SDDPT,<d>,,) beside its navigation sentences, plus RSA, RPM, TTM, DTM and !AIVDM
(bridgecommand/bc src/NMEA.cpp). A plain simulator node takes the position, counts RSA/RPM/TTM/
VDM as ignored (not rejected), decodes DTM W84, and raises no chart-discrepancy alarm (ALR 003):
the simulator's depth is not a real sounder. The same feed into a daemon with a twin
configuration ("twin" in the config file) compares it and raises ALR 003."""

import json
import os
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

# The flat deep west of the builtin world (docs/scene.md): about 16 m below the surface there
# (echotwin_harness.builtin_depth_m); Bridge Command's own terrain says 45 m, 29 m off.
POS = h.to_geo(-3000.0, -3000.0)
BC_DEPTH_M = h.builtin_depth_m(*POS) + 29.0
RAISE_AFTER_S = 2.0   # the twin's persistence, shortened from the 10 s default to keep the test quick
FEED_S = 5.0


def dm3(value, deg_digits, pos, neg):
    """Bridge Command's %02u%06.3f / %03u%06.3f: minutes with three decimals."""
    a = abs(value)
    d = int(a)
    return "%0*d%06.3f,%s" % (deg_digits, d, (a - d) * 60.0, pos if value >= 0 else neg)


def bc_cycle(t):
    """One round of Bridge Command's sensor sentences at UTC time t (its formats, src/NMEA.cpp)."""
    g = time.gmtime(t)
    hms = time.strftime("%H%M%S", g) + ".00"
    lat, lon = dm3(POS[0], 2, "N", "S"), dm3(POS[1], 3, "E", "W")
    s = h.sentence
    return [
        s("GPRMC,%s,A,%s,%s,0.0,0.0,%s,,,A,S" % (hms, lat, lon, time.strftime("%Y%m%d", g))),  # YYYYMMDD date
        s("GPROT,0.0,A"),
        s("GPGLL,%s,%s,%s,A,A" % (lat, lon, hms)),
        s("IIRSA,0.0,A,,V"),
        s("IIRPM,S,1,72.0,100,A") + s("IIRPM,S,2,72.0,100,A"),  # one datagram, two sentences
        s("GPHDT,0.0,T"),
        s("HEROT,0.0,A"),
        s("RATTM,01,1.20,45.0,T,8.0,180.0,T,0.5,3.0,N,TGT01,T,,%s,A" % hms),
        s("GPGGA,%s,%s,%s,1,12,0.0,0.0,M,0.0,M,," % (hms, lat, lon)),
        s("RAZDA,%s,%s,00,00" % (hms, time.strftime("%d,%m,%Y", g))),
        s("RADTM,W84,,,,,,,"),
        s("HEHDT,0.0,T"),
        s("TIROT,0.0,A"),
        s("SDDPT,%.1f,," % BC_DEPTH_M),
        "!AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0*%02X\r\n" % h.nmea_checksum("AIVDM,1,1,,B,15M67FC000G?ufbE`FepT@3n00Sa,0"),
    ]


def chart_discrepancy_active(alrs):
    # $SDALR,hhmmss.ss,003,A,V,CHART DISCREPANCY*hh: field 3 is the alarm condition (A active).
    return any(l.split(",")[2:4] == ["003", "A"] for l in alrs)


class BridgeCommandFeed(unittest.TestCase):
    def test_plain_node_and_twin(self):
        tmp = tempfile.mkdtemp(prefix="echotwin_bc_")
        config = os.path.join(tmp, "twin.json")
        with open(config, "w") as f:
            json.dump({"schema": "echotwin.daemon/1",
                       "ships": [{"twin": {"raise_after_s": RAISE_AFTER_S, "clear_after_s": RAISE_AFTER_S}}]}, f)
        with h.Daemon() as plain, h.Daemon("--config", config) as twin:
            nmea = {d: h.NmeaLines(d) for d in (plain, twin)}
            # A cycle of 15 datagrams in 0.3 s (Bridge Command: 1.4 s), to both daemons.
            feed = h.Feed(plain, twin, round_fn=bc_cycle, gap_s=0.02, period_s=0.0, duration_s=FEED_S)
            feed.start()
            feed.join(FEED_S + 10)
            sent = {k: sum(dgram.count(k + ",") for dgram in feed.sent) for k in ("RPM", "RSA", "TTM", "VDM")}
            st = plain.wait_for(lambda s: s["input"]["ignored"] == sum(sent.values()), what="every ignored kind counted")
            tw = twin.wait_for(lambda s: s["alarms"]["chart_discrepancy"]["active"], timeout=10,
                               what="ALR 003 in the twin configuration")
            time.sleep(1.5)  # one more NMEA output tick carries the ALR
            alrs = {d: n.lines("ALR,") for d, n in nmea.items()}

        # The plain node: the position, nothing refused, the extra kinds ignored, no comparison.
        inp = st["input"]
        self.assertAlmostEqual(st["lat_deg"], POS[0], delta=1e-5)   # ddmm.mmm: 0.0005' = 1e-5 deg
        self.assertAlmostEqual(st["lon_deg"], POS[1], delta=1e-5)
        self.assertEqual(sum(inp["rejected"].values()), 0, inp["rejected"])
        self.assertEqual(inp["ignored_by_kind"], {k: v for k, v in sent.items()})
        self.assertEqual(inp["accepted"] + inp["ignored"] + sum(inp["rejected"].values()), inp["outcomes"])
        self.assertGreater(inp["accepted_by_kind"]["DTM"], 0)
        self.assertEqual(inp["datum"]["local"], "W84")
        self.assertEqual(st["warnings"], [])
        self.assertFalse(st["twin"]["enabled"])
        self.assertEqual(st["twin"]["real_depths"], 0)
        self.assertGreater(st["twin"]["not_real"], 0)
        self.assertFalse(st["alarms"]["chart_discrepancy"]["active"])
        self.assertFalse(chart_discrepancy_active(alrs[plain]), alrs[plain])
        self.assertFalse(st["alarms"]["input_lost"]["active"])

        # The twin configuration: the simulator's DPT is the real sounder, 29 m off: ALR 003.
        self.assertTrue(tw["twin"]["enabled"])
        self.assertGreater(tw["twin"]["pairs"], 0)
        self.assertTrue(chart_discrepancy_active(alrs[twin]), alrs[twin])


if __name__ == "__main__":
    unittest.main()
