"""The live daemon over the builtin world's rock shoal and clay plain (docs/scene.md): its depth
comes from echoes drawn from the sediment under the transducer, and they differ as the sediments do.

echotwind runs the builtin world at L1 (a scene file that only sets the fidelity, gain 0 so that no
sample reaches the echogram stream's -10 dB top, and 1500 m/s water and device); the ship is held on
the shoal's peak (E 800, N 600: 6.0 m, rock, flat at its top), then on the clay plain (E 2500,
N -1500: 44.0 m, slope 0.08 deg). Over each, through the daemon's sockets:
  - /api/state's sounding names the sediment the engine drew (rock, then clay), as does each
    Ping-protocol echotwin_ping_info;
  - the NMEA DPT is the detected depth there (IMO MSC.74(69): +-2.5 % of the depth, or 0.5 m on the
    20 m scale);
  - the echo's S_a from the echogram frames (profile6 power, 16 bits over -90..-10 dB, so 0.0012 dB
    steps) over [P - 3 m, 1.15 P] differs between rock and clay by what the Jackson beam integral
    (seabed_integral.py) gives for the two, within 0.3 dB: each side's S_a holds to the 0.15 dB
    derived in test_seabed_level_l1.py (tables, kernel quadrature, absorption in a pulse; at the
    shoal's 3.5 m the kernel's scale is 1.4 cm against nodes of 0.7 cm, half the relief's rms:
    (0.5)^2/24 = 1 %, 0.05 dB, inside it), the gain (the same at both places) cancels. The integral's rock - clay contrast is many times that,
    so a daemon drawing both from one table fails.
"""

import json
import math
import os
import sys
import tempfile
import threading
import time
import unittest

HERE = os.path.dirname(__file__)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "integration"))
import seabed_integral as si  # noqa: E402
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402

TOL_DB = 0.3
WINDOW_FACTOR = 1.15  # 1.15 P = 47.7 m on the clay plain: inside the 50 m scale
PLACES = {"rock": (800.0, 600.0), "clay": (2500.0, -1500.0)}


def hhmmss(t):
    t = t % 86400
    return "%02d%02d%05.2f" % (int(t // 3600), int(t % 3600 // 60), t % 60)


class Feeder(threading.Thread):
    """Sends GGA + HDT for the current place twice a second, with advancing times."""

    def __init__(self, daemon):
        super().__init__(daemon=True)
        self.d = daemon
        self.place = None
        self.stop = threading.Event()

    def run(self):
        while not self.stop.is_set():
            if self.place:
                lat, lon = self.place
                self.d.send(h.gga(lat, lon, hhmmss(time.time())) + h.hdt(0.0))
            self.stop.wait(0.5)


class SeabedInTheDaemon(unittest.TestCase):
    def test_rock_shoal_and_clay_plain(self):
        si.require_binaries("echotwind", "echotwin")
        tmp = tempfile.mkdtemp(prefix="echotwin-seabed-daemon-")
        scene = os.path.join(tmp, "builtin_l1.json")
        with open(scene, "w") as f:
            json.dump({"schema": "echotwin.scene/1", "name": "builtin world at L1", "fidelity": "L1",
                       "charts": [{"kind": "builtin"}],
                       # One 12 deg beam, as the integral below takes it (without the key the 50 kHz
                       # channel gets its own default width, 30 deg: docs/model.md "Receiver").
                       "transducer": {"beam_width_deg": 12.0},
                       "device": {"range_m": 50, "gain": 0, "sound_speed_mps": 1500},
                       "water": {"sound_speed_mps": 1500}}, f)
        got = {}
        with h.Daemon(scene=scene) as d:
            feeder = Feeder(d)
            feeder.start()
            try:
                for sediment, (e, n) in PLACES.items():
                    lat, lon = h.to_geo(e, n)
                    feeder.place = (lat, lon)
                    st = d.wait_for(lambda s: s["lat_deg"] is not None and abs(s["lat_deg"] - lat) < 1e-6
                                    and s["sounding"]["sediment"] == sediment, timeout=15,
                                    what="the state's sounding over %s" % sediment)
                    truth_m = h.builtin_depth_m(lat, lon) - h.DEFAULT_DRAFT_M
                    self.assertTrue(st["sounding"]["detected"])
                    r = pp.Reader(d.connect_echogram())
                    frames = []
                    while len(frames) < 3:
                        _, _, _, payload6 = r.next_of({pp.PROFILE6}, timeout=10)
                        p6 = pp.profile6(payload6)
                        _, _, _, payloadi = r.next_of({pp.PING_INFO}, timeout=5)
                        info = pp.ping_info(payloadi)
                        self.assertEqual(info["ping_number"], p6["ping_number"])
                        if abs(info["lat_deg"] - lat) < 1e-6 and info["flags"] & 1:
                            self.assertEqual(info["sediment"], sediment)
                            frames.append(p6)
                    # The DPT the daemon sends there is the detected depth.
                    nmea = d.connect_nmea()  # connected now: its ticks are of this place
                    for _ in range(2):  # the second tick: after the frames above
                        line = h.read_until(nmea, lambda x: x[3:6] == "DPT" and x.split(",")[1] != "", timeout=10)
                    dpt = float(line.split(",")[1])
                    # IMO MSC.74(69) Annex 4: +-0.5 m or +-2.5 % of the depth, whichever is greater.
                    self.assertAlmostEqual(dpt, truth_m, delta=max(0.5, 0.025 * truth_m))
                    # S_a from the echogram stream: power back to dB over the device's sample grid.
                    sa = []
                    for p6 in frames:
                        lo, hi = p6["min_pwr_db"], p6["max_pwr_db"]
                        db = [lo + (hi - lo) * u / 65535.0 for u in p6["pwr_results"]]
                        self.assertLess(max(db), hi - 0.5, "a sample at the stream's top would be clipped")
                        step = p6["length_mm"] / 1000.0 / len(db)
                        start = p6["start_mm"] / 1000.0 + 0.5 * step
                        sa.append(si.integrate_sv(start, step, db, truth_m - 3.0, WINDOW_FACTOR * truth_m))
                    self.assertLess(max(sa) / min(sa) - 1, 1e-3)  # L1: the same echo ping after ping
                    got[sediment] = (10 * math.log10(sa[0]), truth_m)
            finally:
                feeder.stop.set()
                feeder.join(2)
        beam = si.Beam(12.0)
        pulse_m = 1500.0 * si.PULSE_50M_SCALE_S / 2
        theta_max = math.degrees(math.acos(1 / WINDOW_FACTOR))
        want = {s: si.sa_db(beam, si.sigma_b_table(s, 50000.0, 1500.0), p, pulse_m, theta_max) for s, (_, p) in got.items()}
        d_got = got["rock"][0] - got["clay"][0]
        d_want = want["rock"] - want["clay"]
        print("rock - clay S_a: daemon %.2f dB, Jackson beam integral %.2f dB (rock %.2f / %.2f, clay %.2f / %.2f)" % (
            d_got, d_want, got["rock"][0], want["rock"], got["clay"][0], want["clay"]))
        self.assertGreater(abs(d_want), 10 * TOL_DB)
        self.assertAlmostEqual(d_got, d_want, delta=TOL_DB)


if __name__ == "__main__":
    unittest.main()
