"""Issue 7: the echogram port read by an independent Ping-protocol decoder (ping_protocol.py, from
docs/protocol.md): framing, checksums, consecutive ping numbers, depth against the documented world;
set requests acting on the device (and visible on NMEA and /api/state); malformed input.

Issue 19: gain on the port is Ping1D's index 0-6 (set and read back), the ping1d gets are answered
as on UDP, and our private 30100 comes only to a client that sent continuous_start for it (a
client that does not ask, such as ping-python, sees only 1300 and 1308)."""

import json
import math
import struct
import sys
import os
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402


class Echogram(unittest.TestCase):
    def test_frames_ping_numbers_and_depth(self):
        lat, lon = h.to_geo(2000, -2500)
        expected = h.builtin_depth_m(lat, lon) - h.DEFAULT_DRAFT_M
        with h.Daemon() as d:
            d.send(h.gga(lat, lon) + h.hdt(0.0))
            st = d.wait_for(lambda s: s["lat_deg"] is not None and abs(s["lat_deg"] - lat) < 1e-6, what="position")
            r = pp.Reader(d.connect_echogram())
            seen = []
            t0 = time.time()
            while len(seen) < 6:
                msg_id, src, dst, payload = r.next_of({pp.PROFILE})
                self.assertEqual(src, 1)
                p = pp.profile(payload)
                msg_id6, _, _, payload6 = r.next()
                self.assertEqual(msg_id6, pp.PROFILE6)
                p6 = pp.profile6(payload6)
                msg_idi, _, _, payloadi = r.next()
                self.assertEqual(msg_idi, pp.PING_INFO)
                info = pp.ping_info(payloadi)
                self.assertEqual(p["ping_number"], p6["ping_number"])
                self.assertEqual(p["ping_number"], info["ping_number"])
                if info["flags"] & 1:
                    seen.append((p, p6, info))
            elapsed = time.time() - t0
            numbers = [x[0]["ping_number"] for x in seen]
            self.assertEqual(numbers, list(range(numbers[0], numbers[0] + len(numbers))), numbers)
            for p, p6, info in seen:
                self.assertAlmostEqual(p["distance_mm"] / 1000.0, expected, delta=h.imo_tolerance_m(expected))
                self.assertAlmostEqual(p6["this_ping_depth_m"], expected, delta=h.imo_tolerance_m(expected))
                self.assertAlmostEqual(info["depth_below_transducer_m"], expected, delta=h.imo_tolerance_m(expected))
                # Detection's confidence: high on a flat bottom held by the track, the same in both.
                self.assertGreaterEqual(p["confidence_pct"], 50)
                self.assertLessEqual(p["confidence_pct"], 100)
                self.assertEqual(p6["ping_depth_measurement_confidence"], p["confidence_pct"])
                self.assertEqual(p["scan_length_mm"], 50000)
                self.assertEqual(p6["length_mm"], 50000)
                self.assertEqual(p6["start_ping_hz"], 50000)
                self.assertEqual(p6["min_pwr_db"], -90.0)
                self.assertEqual(len(p["samples"]), len(p6["pwr_results"]))
                # The echo engine is linked in: 1000 samples per ping (scene device.samples_per_ping),
                # and flag bit 3 says so.
                self.assertEqual(len(p["samples"]), 1000)
                self.assertTrue(info["flags"] & 8)
                # The bottom echo is the strongest return near the depth (within 2 m of it), below
                # half the depth: above that the default scene's transmission line and ring-down
                # (at the receiver's ceiling, gone within about 1.5 m at 50 kHz) are stronger.
                step = 50.0 / len(p6["pwr_results"])
                below = [i for i in range(len(p6["pwr_results"])) if i * step >= expected / 2]
                peak = max(below, key=lambda i: p6["pwr_results"][i]) * step
                self.assertLess(abs(peak - expected), 2.0, peak)
                self.assertAlmostEqual(info["transducer_draft_m"], h.DEFAULT_DRAFT_M, places=5)
                self.assertAlmostEqual(info["range_m"], 50.0)
                self.assertEqual(info["reserved"], 0)
                # Ping time is input time (DESIGN §3): the GGA's time of day on the input clock.
                self.assertLess(abs(info["t_s"] - st["input_t_s"]), 10)
                self.assertAlmostEqual(info["lat_deg"], lat, delta=1e-4)
            self.assertEqual(r.bad_checksums, 0)
            self.assertEqual(r.skipped, 0)
            # 50 m range: 2 pings per second (docs/operations.md).
            self.assertLess(elapsed, 6 * 0.5 + 2.0)

    def test_set_requests_act_on_the_device(self):
        lat, lon = h.to_geo(2000, -2500)
        with h.Daemon() as d:
            d.send(h.gga(lat, lon))
            s = d.connect_echogram()
            r = pp.Reader(s)
            s.sendall(pp.frame(pp.GENERAL_REQUEST, struct.pack("<H", pp.PROTOCOL_VERSION)))
            msg_id, _, dst, payload = r.next_of({pp.PROTOCOL_VERSION, pp.NACK})
            self.assertEqual(msg_id, pp.PROTOCOL_VERSION)
            self.assertEqual(tuple(payload[:3]), (1, 0, 0))
            # Ping1D's gain index 5 is our gain round(5 * 9 / 6) = 8 (docs/protocol.md "Gain").
            s.sendall(pp.frame(pp.SET_GAIN, bytes([5])))
            msg_id, _, _, payload = r.next_of({pp.ACK, pp.NACK})
            self.assertEqual((msg_id, struct.unpack("<H", payload[:2])[0]), (pp.ACK, pp.SET_GAIN))
            self.assertEqual(json.loads(d.http_get("/api/settings"))["gain"], 8)
            s.sendall(pp.frame(pp.SET_GAIN, bytes([7])))
            msg_id, _, _, payload = r.next_of({pp.ACK, pp.NACK})
            self.assertEqual(msg_id, pp.NACK)
            self.assertIn(b"outside 0..6", payload)
            # The ping1d get of the gain: the index again.
            s.sendall(pp.frame(pp.GENERAL_REQUEST, struct.pack("<H", 1207)))
            msg_id, _, _, payload = r.next_of({1207, pp.NACK})
            self.assertEqual((msg_id, struct.unpack("<I", payload)[0]), (1207, 5))
            s.sendall(pp.frame(pp.SET_RANGE, struct.pack("<II", 0, 18000)))
            msg_id, _, _, _ = r.next_of({pp.ACK, pp.NACK})
            self.assertEqual(msg_id, pp.ACK)
            # The next profiles carry the new range (20 m: the smallest scale covering 18 m) and gain.
            deadline = time.time() + 10
            while True:
                p = pp.profile(r.next_of({pp.PROFILE})[3])
                if p["scan_length_mm"] == 20000:
                    break
                self.assertLess(time.time(), deadline)
            self.assertEqual(p["gain_setting"], 5)
            # The NMEA DPT range field follows the device.
            nm = d.connect_nmea()
            h.read_until(nm, lambda l: l.startswith("$SDDPT") and l.strip().split(",")[3].startswith("20"))
            # Transmission off: pings stop, the NMEA depth blanks.
            s.sendall(pp.frame(pp.SET_PING_ENABLE, bytes([0])))
            self.assertEqual(r.next_of({pp.ACK, pp.NACK})[0], pp.ACK)
            line = h.read_until(nm, lambda l: l.startswith("$SDDPT"))
            line = h.read_until(nm, lambda l: l.startswith("$SDDPT"))
            self.assertTrue(line.startswith("$SDDPT,,"), line)
            m = d.metrics()
            self.assertGreaterEqual(m["echotwin_control_requests_total"], 3)
            self.assertGreaterEqual(m["echotwin_control_refused_total"], 1)
            s.sendall(pp.frame(pp.SET_PING_ENABLE, bytes([1])))
            self.assertEqual(r.next_of({pp.ACK, pp.NACK})[0], pp.ACK)
            pp.profile(r.next_of({pp.PROFILE})[3])

    def test_ping_info_only_on_request(self):
        with h.Daemon() as d:
            d.send(h.gga(*h.to_geo(2000, -2500)))
            s = d.connect_echogram(info=False)
            r = pp.Reader(s)
            ids = [r.next()[0] for _ in range(8)]  # four pings
            self.assertEqual(set(ids), {pp.PROFILE, pp.PROFILE6}, ids)
            s.sendall(pp.frame(1400, struct.pack("<H", pp.PING_INFO)))  # continuous_start
            msg_id, _, _, payload = r.next_of({pp.ACK, pp.NACK})
            self.assertEqual((msg_id, struct.unpack("<H", payload[:2])[0]), (pp.ACK, 1400))
            # From the ack on, every ping is 1300, 1308, 30100 with one ping number.
            for _ in range(2):
                p = pp.profile(r.next_of({pp.PROFILE})[3])
                self.assertEqual(r.next()[0], pp.PROFILE6)
                msg_id, _, _, payload = r.next()
                self.assertEqual(msg_id, pp.PING_INFO)
                self.assertEqual(pp.ping_info(payload)["ping_number"], p["ping_number"])
            s.sendall(pp.frame(1401, struct.pack("<H", pp.PING_INFO)))  # continuous_stop
            while r.next()[0] != pp.ACK:
                pass
            ids = [r.next()[0] for _ in range(6)]
            self.assertNotIn(pp.PING_INFO, ids)
            s.sendall(pp.frame(1400, struct.pack("<H", 1211)))
            msg_id, _, _, payload = r.next_of({pp.ACK, pp.NACK})
            self.assertEqual(msg_id, pp.NACK)  # only 1300, 1308 and 30100 stream

    def test_echotwin_tap_prints_json_lines(self):
        import json
        import subprocess
        with h.Daemon() as d:
            d.send(h.gga(*h.to_geo(2000, -2500)))
            p = subprocess.run([os.path.join(h.BIN, "echotwin"), "tap", "tcp://127.0.0.1:%d" % d.echo_port,
                                "--count", "6", "--summary", "--duration-s", "20"],
                               capture_output=True, text=True, timeout=30)
            self.assertEqual(p.returncode, 0, p.stderr)
            frames = [json.loads(l) for l in p.stdout.splitlines()]
            self.assertEqual(len(frames), 6)
            names = [f["name"] for f in frames]
            self.assertEqual(names[:3], ["profile", "profile6_t", "echotwin_ping_info"])
            self.assertEqual(frames[3]["ping_number"], frames[0]["ping_number"] + 1)
            self.assertEqual(frames[0]["profile_data"], [])
            bad = subprocess.run([os.path.join(h.BIN, "echotwin"), "tap", "nonsense"], capture_output=True, text=True, timeout=10)
            self.assertNotEqual(bad.returncode, 0)
            self.assertIn("nonsense", bad.stderr)

    def test_garbage_and_oversized_requests_close_only_that_client(self):
        with h.Daemon() as d:
            good = pp.Reader(d.connect_echogram())
            bad = d.connect_echogram()
            bad.sendall(b"BR" + struct.pack("<HHBB", 60000, 1005, 0, 1) + b"x" * 3000)
            bad.settimeout(5)
            closed = False
            try:
                while bad.recv(65536):
                    pass
                closed = True
            except OSError:
                closed = True
            self.assertTrue(closed)
            for _ in range(3):
                good.next_of({pp.PROFILE})
            self.assertTrue(d.alive())
            self.assertGreaterEqual(d.metrics()["echotwin_client_protocol_errors_total"], 1)


if __name__ == "__main__":
    unittest.main()
