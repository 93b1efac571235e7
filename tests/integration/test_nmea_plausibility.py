"""Issue 18 item 5: physically absurd input is refused, counted as `implausible`, and stale attitude
ages out.

- RMC at 1 000 000 kn, VHW at 1e6 kn, XDR roll 359 deg, PSXN pitch 89 deg, a TAG c: in the year
  33658 and a ZDA of the year 9999 are refused whole and counted under
  echotwin_input_rejected_total{reason="implausible"}; the ship stays where it was (no dead
  reckoning at 1e6 kn) and keeps its depth.
- One large but possible roll (75 deg, within max_roll_deg) from a sensor that then falls silent:
  the roll is used while fresh and, within the attitude timeout (attitude_stale_after_s, 3 s by
  default) plus a ping, reads level and stale, and the depth is back to the level ship's.
- One heave of +4 m (PSXN,23 heave is + down: -4.00) from a sensor that then falls silent: the
  depth moves by the heave while it is fresh and stops moving (back to the level ship's) once it
  has aged out. Before this, it stayed 4 m too deep for as long as no new sample came.
"""

import os
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
from test_nmea_input_kinds import tagged  # noqa: E402

ATTITUDE_TIMEOUT_S = 3.0   # core/scene/inputs_config.hpp default attitude_stale_after_s
# A ping at the deepest default range comes at least every second (server/pipeline.cpp); two
# cover the ping that was running when the attitude aged out.
PING_S = 2.0
HEAVE_M = 4.0
# The depth of one place read by two pings: the builtin world's speckle moves the detected bottom
# by a few centimetres at 20 m (harness imo_tolerance_m is the standard's bound of 0.5 m, used here).
TOL_M = h.imo_tolerance_m(20.0)


def depth(d):
    return d.state()["sounding"]["depth_below_transducer_m"]


def implausible(d):
    return d.metrics()['echotwin_input_rejected_total{reason="implausible"}']


def main():
    lat, lon = h.to_geo(700, 500)
    with h.Daemon() as d:
        stop = threading.Event()

        def feed():
            # A fixed position and heading twice a second: the ship lies still.
            while not stop.is_set():
                d.send(h.gga(lat, lon, time.strftime("%H%M%S.00", time.gmtime())) + h.hdt(90.0))
                time.sleep(0.5)

        t = threading.Thread(target=feed, daemon=True)
        t.start()
        try:
            d.wait_for(lambda s: s["sounding"]["depth_below_transducer_m"] is not None, what="a depth")
            time.sleep(1.0)
            level = depth(d)
            before = d.state()
            assert implausible(d) == 0

            now = time.time()
            tod = time.strftime("%H%M%S.00", time.gmtime(now))
            absurd = [
                h.sentence("GPRMC,%s,A,%s,%s,1000000.0,90.0,%s,,,A" % (
                    tod, h.dm(lat, 2, "N", "S"), h.dm(lon, 3, "E", "W"), time.strftime("%d%m%y", time.gmtime(now)))),
                h.sentence("VWVHW,,T,,M,1000000.0,N,,K"),
                h.sentence("APXDR,A,359.0,D,ROLL,A,0.0,D,PTCH"),
                h.sentence("PSXN,23,0.0,89.0,90.0,0.00"),
                tagged("GP0001", "GPHDT,91.0,T", 999999999999),  # c: in s (12 digits): the year 33658
                h.sentence("GPZDA,%s,17,12,9999,00,00" % tod),
            ]
            for line in absurd:
                d.send(line)
            s = d.wait_for(lambda s: s["input"]["rejected"]["implausible"] == len(absurd), timeout=5,
                           what="every absurd sentence refused as implausible")
            assert implausible(d) == len(absurd)
            # Nothing of it was believed: speed, attitude, time and place are as before.
            assert s["sog_kn"] is None and s["stw_kn"] is None, (s["sog_kn"], s["stw_kn"])
            assert s["roll_deg"] is None and s["pitch_deg"] is None, (s["roll_deg"], s["pitch_deg"])
            assert abs(s["input_t_s"] - time.time()) < 60, s["input_t_s"]
            assert abs(s["lat_deg"] - before["lat_deg"]) < 1e-6 and abs(s["lon_deg"] - before["lon_deg"]) < 1e-6
            assert not s["alarms"]["input_lost"]["active"], s["alarms"]
            time.sleep(PING_S)
            assert abs(depth(d) - level) < TOL_M, (depth(d), level)

            # One large roll, then silence: used while fresh, level again within the timeout.
            d.send(h.sentence("APXDR,A,75.0,D,ROLL,A,0.0,D,PTCH"))
            s = d.wait_for(lambda s: s["roll_deg"] == 75.0, timeout=2, what="the roll taken")
            sent = time.time()
            s = d.wait_for(lambda s: "roll" in s["stale"], timeout=ATTITUDE_TIMEOUT_S + 2, what="the roll stale")
            assert time.time() - sent <= ATTITUDE_TIMEOUT_S + 1.0, time.time() - sent
            assert s["roll_deg"] == 0.0, s["roll_deg"]
            d.wait_for(lambda s: s["sounding"]["depth_below_transducer_m"] is not None and
                       abs(s["sounding"]["depth_below_transducer_m"] - level) < TOL_M,
                       timeout=PING_S + 1, what="the level ship's depth back after the roll aged out")

            # One heave of +4 m (up), then silence: the depth moves while it is fresh, then stops moving.
            d.send(h.sentence("PSXN,23,0.0,0.0,90.0,-%.2f" % HEAVE_M))
            d.wait_for(lambda s: s["heave_m"] == HEAVE_M, timeout=2, what="the heave taken")
            heaved = d.wait_for(lambda s: s["sounding"]["depth_below_transducer_m"] is not None and
                                abs(s["sounding"]["depth_below_transducer_m"] - (level + HEAVE_M)) < TOL_M,
                                timeout=ATTITUDE_TIMEOUT_S, what="the depth moved by the heave")
            d.wait_for(lambda s: "heave" in s["stale"] and s["heave_m"] == 0.0, timeout=ATTITUDE_TIMEOUT_S + 2,
                       what="the heave aged out")
            d.wait_for(lambda s: s["sounding"]["depth_below_transducer_m"] is not None and
                       abs(s["sounding"]["depth_below_transducer_m"] - level) < TOL_M,
                       timeout=PING_S + 1, what="the depth no longer moved by the silent heave")
            print("level %.2f m, heaved %.2f m, back %.2f m; %d implausible refused" % (
                level, heaved["sounding"]["depth_below_transducer_m"], depth(d), implausible(d)))
        finally:
            stop.set()
    print("test_nmea_plausibility: ok")


if __name__ == "__main__":
    main()
