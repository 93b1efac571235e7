"""Issue 16 item 3: each ship pings on its own phase of the ping interval (server/pipeline.hpp
schedule_phase(i) = frac(i x 0.6180339887), docs/performance.md "Fan-out latency: each ship on its
own phase"), and `echotwin replay` of a ship of a fleet config runs that ship on that phase, the
same bytes every time.

A recording of own-ship fixes without a time field (GGA with an empty UTC field, and HDT) is
replayed as ship 0 and as ship 2 of a three-ship config, twice each, with NMEA and Ping-protocol
frames out. Without sentence times the input clock's offset stays 0 (docs/protocol.md: a ping's t_s
is the daemon clock's instant plus that offset), so a ping's t_s in its echotwin_ping_info (30100)
is the scheduled instant itself, on the recording's receive-time clock:
- ship 0 (phase 0) pings on whole multiples of the ping interval, as every recording made before
  the phases did;
- ship 2 pings at (k + frac(2 x 0.6180339887)) x interval = (k + 0.2360680) x 0.5 s;
- each replay gives the same NMEA and frame bytes as its twin.
The instants are doubles printed from sums of the recording's times; 1 us covers their rounding
(a double near 1.8e9 s resolves 2.4e-7 s) and is far below the 118 ms the phase moves ship 2 by.
"""

import math
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402

ECHOTWIN = os.path.join(h.BIN, "echotwin")
GOLDEN = 0.6180339887498949  # server/pipeline.hpp schedule_phase, restated (the documented contract)
PING_INTERVAL_S = 0.5        # the builtin scene's 50 m range (test_record_replay checks it)
ROUNDING_S = 1e-6


def phase(ship):
    x = ship * GOLDEN
    return x - math.floor(x)


class ReplayPhases(unittest.TestCase):
    def test_each_ship_replays_on_its_phase_byte_identically(self):
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "fleet.json")
            with open(cfg, "w") as f:
                f.write('{"schema": "echotwin.daemon/1", "seed": 3, "ships": [{"id": "a"}, {"id": "b"}, {"id": "c"}]}')
            # 20 s of fixes at 4 Hz, receive times off the ping grid (0.0371 s past a quarter second).
            t0 = 1765627200.0371
            rec = os.path.join(tmp, "run.rec")
            with open(rec, "w") as f:
                for i in range(80):
                    f.write("#@ t=%.6f lines=2\n%s%s" % (t0 + 0.25 * i, h.gga(50.10, -10.10 + 1e-5 * i, ""), h.hdt(90.0)))

            def run(ship, n):
                nmea = os.path.join(tmp, "nmea-%s-%d" % (ship, n))
                frames = os.path.join(tmp, "frames-%s-%d" % (ship, n))
                p = subprocess.run([ECHOTWIN, "replay", "--input", rec, "--config", cfg, "--ship", ship, "--nmea-out", nmea,
                                    "--frames-out", frames, "--frames-format", "ping"], capture_output=True, timeout=120)
                self.assertEqual(p.returncode, 0, p.stderr)
                with open(nmea, "rb") as a, open(frames, "rb") as b:
                    return a.read(), b.read()

            for ship in (0, 2):
                first, second = run(str(ship), 1), run(str(ship), 2)
                self.assertEqual(first, second, "ship %d: the two replays differ" % ship)
                self.assertIn(b"$SDDPT,", first[0])
                pings = pp.ping_infos(first[1])
                self.assertGreaterEqual(len(pings), 30, "ship %d: %d pings in 20 s" % (ship, len(pings)))
                want = phase(ship) * PING_INTERVAL_S
                for p in pings:
                    self.assertEqual(p["ship_index"], ship)
                    into = math.fmod(p["t_s"], PING_INTERVAL_S)
                    self.assertAlmostEqual(into, want, delta=ROUNDING_S,
                                           msg="ship %d ping %d at %.6f s: %.6f s into its interval, its phase is %.6f s"
                                           % (ship, p["ping_number"], p["t_s"], into, want))
                gaps = {round(b["t_s"] - a["t_s"], 6) for a, b in zip(pings, pings[1:])}
                self.assertEqual(gaps, {PING_INTERVAL_S}, "ship %d: ping gaps %s" % (ship, sorted(gaps)))


if __name__ == "__main__":
    unittest.main()
