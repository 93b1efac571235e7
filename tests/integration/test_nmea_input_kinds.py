"""Issue 3: every input sentence kind over UDP to the daemon, plain, in TAG blocks, as IEC 61162-450
datagrams and several per datagram; the daemon's /api/state must show what was sent."""

import datetime
import functools
import time
import unittest

import echotwin_harness as h


def cs(body):
    return functools.reduce(lambda a, c: a ^ ord(c), body, 0)


def tag(fields):
    return "\\%s*%02X\\" % (fields, cs(fields))


def tagged(source, body, t_s, n=1):
    return tag("s:%s,n:%d,c:%d" % (source, n, int(t_s))) + h.sentence(body)


def iec450(*lines):
    return b"UdPbC\x00" + "".join(lines).encode("ascii")


def utc_parts(t_s):
    d = datetime.datetime.fromtimestamp(t_s, datetime.timezone.utc)
    return d.strftime("%H%M%S.00"), d


class InputKinds(unittest.TestCase):
    def kinds(self, s):
        return s["input"]["accepted_by_kind"]

    def test_bridge_command_plain_one_per_datagram(self):
        with h.Daemon() as dmn:
            # The clock is read once the daemon is up: its start can take seconds on a loaded machine.
            now = time.time()
            tod, d = utc_parts(now)
            # Bridge Command: RMC with YYYYMMDD, HEHDT and GPHDT, GPROT, DPT, one sentence per datagram.
            for body in ("GPRMC,%s,A,5006.000,N,01006.000,W,8.5,91.5,%s,,,A,S" % (tod, d.strftime("%Y%m%d")),
                         "HEHDT,92.5,T", "GPHDT,92.0,T", "GPROT,-3.5,A", "SDDPT,23.4,,"):
                dmn.send(h.sentence(body))
            s = dmn.wait_for(lambda s: s["input"]["accepted"] == 5, what="five Bridge Command sentences")
            # State at the daemon's "now": dead reckoned from the fix along COG for at most 2 s
            # (8.5 kn: under 9 m, 1.3e-4 deg of longitude here).
            self.assertAlmostEqual(s["lat_deg"], 50.1, delta=2e-5)
            self.assertAlmostEqual(s["lon_deg"], -10.1, delta=1.5e-4)
            self.assertAlmostEqual(s["sog_kn"], 8.5)
            self.assertAlmostEqual(s["cog_deg"], 91.5)
            self.assertAlmostEqual(s["heading_deg"], 92.5, delta=0.05)  # HEHDT came first and holds
            self.assertAlmostEqual(s["rot_deg_per_min"], -3.5)
            self.assertIsNone(s["roll_deg"])  # Bridge Command sends no roll: upright
            self.assertEqual(s["input"]["estimator"]["superseded"], 1)  # the GPHDT
            # The RMC's own date and time set the input clock: within a second of the wall clock.
            self.assertLess(abs(s["input_t_s"] - s["t_s"]), 1.5)

    def test_several_per_datagram(self):
        with h.Daemon() as dmn:
            # The clock is read once the daemon is up: its start can take seconds on a loaded machine.
            now = time.time()
            tod, d = utc_parts(now)
            dgram = "".join(h.sentence(b) for b in (
                "GPGGA,%s,5006.600,N,01006.000,W,1,10,0.9,0.0,M,50.0,M,," % tod,
                "GPVTG,45.0,T,44.0,M,6.0,N,11.1,K,A",
                "GPZDA,%s,%02d,%02d,%04d,00,00" % (tod, d.day, d.month, d.year),
                "GNTHS,244.28,A",
                "APXDR,A,3.861,D,ROLL,A,-1.5,D,PTCH",
                "IIXDR,C,,C,AIRTEMP,A,-1.0,D,HEEL,A,2.9,D,TRIM",
                "HEROT,12.0,A",
                "VWVHW,,T,,M,5.5,N,10.2,K"))
            dmn.send(dgram)
            s = dmn.wait_for(lambda s: s["input"]["accepted"] == 8, what="eight sentences in one datagram")
            self.assertAlmostEqual(s["lat_deg"], 50.11, delta=6e-5)  # dead reckoned <= 2 s at 6 kn
            self.assertAlmostEqual(s["cog_deg"], 45.0)
            self.assertAlmostEqual(s["sog_kn"], 6.0)
            self.assertAlmostEqual(s["heading_deg"], 244.28, delta=0.5)  # + ROT dead reckoning, <= 2 s
            self.assertAlmostEqual(s["roll_deg"], 3.861)   # the first XDR holds roll and pitch
            self.assertAlmostEqual(s["pitch_deg"], -1.5)
            self.assertAlmostEqual(s["stw_kn"], 5.5)
            k = self.kinds(s)
            for kind in ("GGA", "VTG", "ZDA", "THS", "XDR", "ROT", "VHW"):
                self.assertIn(kind, k)

    def test_tag_blocks(self):
        with h.Daemon() as dmn:
            now = time.time()  # read once the daemon is up (its start can take seconds under load)
            for line in (tagged("EC0001", "ECGLL,5119.881,N,00125.169,E,164326,A,D", now),
                         tagged("SD0001", "SDHDG,229.8,,,1.3,E", now),
                         tagged("II0001", "IIVHW,231.3,T,229.9,M,6.6,N,12.3,K", now),
                         tagged("PS0001", "PSXN,23,0.30,-0.97,298.57,0.13", now)):
                dmn.send(line)
            s = dmn.wait_for(lambda s: s["input"]["tag_blocks"] == 4, what="four TAG-blocked sentences")
            self.assertAlmostEqual(s["lat_deg"], 51.331350, places=6)
            self.assertAlmostEqual(s["heading_deg"], 231.1, places=6)  # HDG: 229.8 + 1.3 E
            self.assertAlmostEqual(s["stw_kn"], 6.6)
            self.assertAlmostEqual(s["roll_deg"], 0.30)
            self.assertAlmostEqual(s["pitch_deg"], -0.97)
            self.assertAlmostEqual(s["heave_m"], -0.13)  # Seapath heave is + down, ours + up
            self.assertLess(s["age_s"]["position"], 3.0)  # the TAG c: time, not the GLL's 16:43:26
            # A TAG block with a wrong checksum is refused, the sentence with it.
            dmn.send("\\s:SD0001,c:%d*00\\" % int(now) + h.sentence("SDHDG,10.0,,,1.3,E"))
            s = dmn.wait_for(lambda s: s["input"]["rejected"]["bad_tag_checksum"] == 1, what="bad TAG checksum")
            self.assertAlmostEqual(s["heading_deg"], 231.1, places=6)

    def test_iec_61162_450(self):
        with h.Daemon() as dmn:
            now = time.time()  # read once the daemon is up (its start can take seconds under load)
            tod, _ = utc_parts(now)
            dmn.send(iec450(tagged("GN0001", "GNGNS,%s,5006.000,N,01006.000,W,AA,12,0.8,3.0,40.0,," % tod, now)))
            dmn.send(iec450(tagged("HE0002", "PASHR,%s,010.51,T,+00.39,-00.79,-00.84,0.151,0.075,0.555,1,0" % tod, now, 1),
                            tagged("HE0002", "PFEC,GPatt,11.0,+01.5,-02.5", now, 2),
                            tagged("HE0002", "HEHRM,12.5,5.2,15.3,13.7,A,16.8,15.1,121519,23,03", now, 3)))
            # Our own output sentences are read too (a second echotwin, a loop-back).
            dmn.send(iec450(tagged("SD0001", "SDDBT,7.7,f,2.3,M,1.3,F", now), tagged("SD0001", "SDDBS,8.0,f,2.4,M,1.3,F", now),
                            tagged("SD0001", "SDDBK,7.0,f,2.1,M,1.2,F", now),
                            tagged("SD0001", "SDALR,%s,001,A,V,SHALLOW DEPTH" % tod, now),
                            tagged("SD0001", "SDHBT,50.0,A,7", now)))
            s = dmn.wait_for(lambda s: s["input"]["accepted"] == 9, what="nine -450 sentences")
            self.assertEqual(s["input"]["iec450_datagrams"], 3)
            self.assertAlmostEqual(s["lat_deg"], 50.1, places=9)
            self.assertAlmostEqual(s["heading_deg"], 10.51)  # PASHR first; GPatt superseded
            self.assertAlmostEqual(s["roll_deg"], 0.39)
            self.assertAlmostEqual(s["pitch_deg"], -0.79)
            self.assertAlmostEqual(s["heave_m"], -0.84)
            k = self.kinds(s)
            for kind in ("GNS", "PASHR", "PFEC_GPATT", "HRM", "DBT_DBS_DBK", "ALR", "HBT"):
                self.assertIn(kind, k)
            self.assertEqual(k["DBT_DBS_DBK"], 3)
            m = dmn.metrics()
            self.assertEqual(m['echotwin_input_iec450_datagrams_total'], 3)

    def test_allow_list_and_missing_checksum(self):
        with h.Daemon("--nmea-allow", "127.0.0.2") as dmn:
            dmn.send(h.hdt(45.0))  # from 127.0.0.1: not allowed
            s = dmn.wait_for(lambda s: s["input"]["rejected"]["source_not_allowed"] == 1, what="refused sender")
            self.assertIsNone(s["heading_deg"])
        with h.Daemon() as dmn:
            dmn.send(b"$HEHDT,45.0,T\r\n")
            s = dmn.wait_for(lambda s: s["input"]["rejected"]["missing_checksum"] == 1, what="missing checksum")
            self.assertIsNone(s["heading_deg"])


if __name__ == "__main__":
    unittest.main()
