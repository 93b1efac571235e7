"""Issue 7 reliability, each bounded in time: 200 clients connecting and disconnecting, the input
stopping (alarm, blank depth, recovery), kill -9 and restart with the logbook intact, configuration
errors, UDP and IEC 61162-450 output, several ships on one input told apart by TAG source id."""

import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402


def gga_now(lat, lon):
    """GGA with the wall clock's time of day, so the input clock advances with the wall clock."""
    return h.gga(lat, lon, time.strftime("%H%M%S.00", time.gmtime()))


def tagged(source, body):
    inner = "s:%s" % source
    return "\\%s*%02X\\%s" % (inner, h.nmea_checksum(inner), h.sentence(body))


class Reliability(unittest.TestCase):
    def test_200_clients_connect_and_disconnect(self):
        with h.Daemon() as d:
            for i in range(200):
                port = (d.tcp_port, d.echo_port, d.http_port)[i % 3]
                s = socket.create_connection(("127.0.0.1", port), timeout=5)
                if i % 2:
                    s.sendall(b"GET /metrics HTTP/1.1\r\n\r\n" if port == d.http_port else b"hello")
                s.close()
            self.assertTrue(d.alive())
            m = d.metrics()
            deadline = time.time() + 5
            while (m['echotwin_clients{kind="nmea"}'] or m['echotwin_clients{kind="echogram"}']) and time.time() < deadline:
                time.sleep(0.1)
                m = d.metrics()
            self.assertEqual(m['echotwin_clients{kind="nmea"}'], 0)
            self.assertEqual(m['echotwin_clients{kind="echogram"}'], 0)
            reader = d.connect_nmea()
            h.read_until(reader, lambda l: l.startswith("$SDDPT"))

    def test_input_stopping_alarms_blanks_and_recovers(self):
        lat, lon = h.to_geo(2000, -2500)
        with h.Daemon() as d:
            reader = d.connect_nmea()
            for _ in range(3):
                d.send(h.gga(lat, lon))
                time.sleep(0.5)
            h.read_until(reader, lambda l: l.startswith("$SDDPT,") and not l.startswith("$SDDPT,,"))
            # Silence: the scene's input timeout is 5 s.
            t0 = time.time()
            alr = h.read_until(reader, lambda l: l.startswith("$SDALR") and ",002,A," in l, timeout=15)
            self.assertTrue(h.checksum_ok(alr))
            self.assertLess(time.time() - t0, 10)
            dpt = h.read_until(reader, lambda l: l.startswith("$SDDPT"))
            self.assertTrue(dpt.startswith("$SDDPT,,"), dpt)
            dbt = h.read_until(reader, lambda l: l.startswith("$SDDBT"))
            self.assertTrue(dbt.startswith("$SDDBT,,f,,M,,F*"), dbt)
            m = d.metrics()
            self.assertEqual(m['echotwin_alarm_active{alarm="input_lost"}'], 1)
            # Recovery.
            d.send(h.gga(lat, lon))
            h.read_until(reader, lambda l: l.startswith("$SDALR") and ",002,V," in l, timeout=5)
            d.send(h.gga(lat, lon))
            h.read_until(reader, lambda l: l.startswith("$SDDPT,") and not l.startswith("$SDDPT,,"), timeout=5)

    def test_kill_9_and_restart_keep_the_logbook(self):
        lat, lon = h.to_geo(2000, -2500)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "logbook.sqlite")
            d = h.Daemon("--logbook", path)
            d.__enter__()
            try:
                t0 = time.time()
                while time.time() - t0 < 4.5:
                    d.send(gga_now(lat, lon))
                    time.sleep(0.25)
                d.proc.send_signal(signal.SIGKILL)
                d.proc.wait()
            finally:
                d.__exit__(None, None, None)
            killed_at = time.time()
            db = sqlite3.connect(path)
            self.assertEqual(db.execute("PRAGMA integrity_check").fetchone()[0], "ok")
            rows = db.execute("SELECT t_s, depth_below_transducer_m FROM logbook ORDER BY t_s").fetchall()
            db.close()
            # One row per second, lost at most the last: 4.5 s alive gives at least 3 rows.
            self.assertGreaterEqual(len(rows), 3, rows)
            ts = [r[0] for r in rows]
            self.assertEqual(ts, sorted(set(ts)))
            self.assertTrue(all(b - a == 1 for a, b in zip(ts, ts[1:])), ts)
            self.assertTrue(any(r[1] is not None for r in rows))
            with h.Daemon("--logbook", path) as d2:
                t1 = time.time()
                while time.time() - t1 < 3.5:
                    d2.send(gga_now(lat, lon))
                    time.sleep(0.25)
            db = sqlite3.connect(path)
            self.assertEqual(db.execute("PRAGMA integrity_check").fetchone()[0], "ok")
            after = [r[0] for r in db.execute("SELECT t_s FROM logbook ORDER BY t_s")]
            db.close()
            self.assertEqual(after[:len(ts)], ts)  # intact
            self.assertGreaterEqual(len(after), len(ts) + 2)
            gap = [b - a for a, b in zip(after, after[1:]) if b - a != 1]
            self.assertLessEqual(len(gap), 1)  # one gap: the restart
            self.assertLess(time.time() - killed_at, 30)

    def test_config_errors_name_file_pointer_and_reason(self):
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "daemon.json")
            cases = [
                ({"schema": "echotwin.daemon/1", "ships": [{"nmea": {"sentences": ["DPT", "GGA"]}}]},
                 "/ships/0/nmea/sentences/1", "is not DPT, DBT, DBS or DBK"),
                ({"schema": "echotwin.daemon/1", "limits": {"colour": 1}}, "/limits/colour", "unknown key"),
                ({"schema": "echotwin.daemon/2"}, "/schema", "echotwin.daemon/1"),
                ({"schema": "echotwin.daemon/1", "ships": [{"id": "a"}, {"id": "a"}]}, "/ships/1/id", "names two ships"),
                ({"schema": "echotwin.daemon/1", "ships": [{"scene": "missing.json"}]}, "/ships/0/scene", "missing.json"),
            ]
            for doc, pointer, reason in cases:
                with open(cfg, "w") as f:
                    json.dump(doc, f)
                p = subprocess.run([os.path.join(h.BIN, "echotwind"), "--config", cfg, "--http", "127.0.0.1:0"],
                                   capture_output=True, text=True, timeout=20)
                self.assertEqual(p.returncode, 2, p.stdout + p.stderr)
                out = p.stdout + p.stderr
                self.assertIn(cfg, out)
                self.assertIn(pointer, out)
                self.assertIn(reason, out)

    def test_udp_and_iec450_outputs(self):
        rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        rx.bind(("127.0.0.1", 0))
        rx450 = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        rx450.bind(("127.0.0.1", 0))
        rx.settimeout(5)
        rx450.settimeout(5)
        lat, lon = h.to_geo(2000, -2500)
        expected = h.builtin_depth_m(lat, lon) - h.DEFAULT_DRAFT_M
        with h.Daemon("--nmea-out", "udp://127.0.0.1:%d" % rx.getsockname()[1],
                      "--iec450-out", "127.0.0.1:%d" % rx450.getsockname()[1], "--iec450-source", "SD0042",
                      "--sentences", "DPT", "--sentences", "DBT") as d:
            d.send(h.gga(lat, lon))
            d.wait_for(lambda s: s["sounding"]["depth_below_transducer_m"] is not None, what="depth")
            time.sleep(1.2)
            while True:
                data = rx.recv(2048).decode("ascii")
                lines = [l for l in data.split("\r\n") if l]
                if lines[0].startswith("$SDDPT,") and not lines[0].startswith("$SDDPT,,"):
                    break
            self.assertEqual([l[3:6] for l in lines if not l.startswith("$SDALR") and not l.startswith("$SDHBT")], ["DPT", "DBT"])
            self.assertTrue(all(h.checksum_ok(l) for l in lines))
            self.assertAlmostEqual(float(lines[0].split(",")[1]), expected, delta=h.imo_tolerance_m(expected))
            seen = []
            while len(seen) < 4:
                dg = rx450.recv(2048)
                self.assertEqual(dg[:6], b"UdPbC\0")
                text = dg[6:].decode("ascii")
                self.assertTrue(text.startswith("\\"), text)
                tag, sentence = text[1:].split("\\", 1)
                body, cs = tag.rsplit("*", 1)
                self.assertEqual(int(cs, 16), h.nmea_checksum(body))
                fields = dict(f.split(":", 1) for f in body.split(","))
                self.assertEqual(fields["s"], "SD0042")
                self.assertTrue(h.checksum_ok(sentence))
                self.assertEqual(sentence.count("\r\n"), 1)
                seen.append(int(fields["n"]))
            self.assertEqual(seen, list(range(seen[0], seen[0] + 4)))
        rx.close()
        rx450.close()

    def test_two_ships_on_one_input_by_source_id(self):
        a = h.to_geo(2000, -2500)
        b = h.to_geo(-1500, 0)
        da = h.builtin_depth_m(*a) - h.DEFAULT_DRAFT_M
        db = h.builtin_depth_m(*b) - h.DEFAULT_DRAFT_M
        self.assertGreater(abs(da - db), 1.0)
        udp = h.free_port(socket.SOCK_DGRAM)
        outs = [h.free_port(), h.free_port()]
        http = h.free_port()
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "fleet.json")
            with open(cfg, "w") as f:
                json.dump({"schema": "echotwin.daemon/1", "http": ["127.0.0.1:%d" % http],
                           "ships": [{"id": "alpha", "scene": "builtin", "nmea_in": ["udp://127.0.0.1:%d" % udp],
                                      "source_ids": ["GP0001"], "nmea_out": ["tcp://127.0.0.1:%d" % outs[0]],
                                      "echogram_out": []},
                                     {"id": "bravo", "nmea_in": ["udp://127.0.0.1:%d" % udp],
                                      "source_ids": ["GP0002"], "nmea_out": ["tcp://127.0.0.1:%d" % outs[1]]}]}, f)
            p = subprocess.Popen([os.path.join(h.BIN, "echotwind"), "--config", cfg, "--log-level", "warn"],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
            try:
                deadline = time.time() + 20
                readers = []
                while not readers and time.time() < deadline:
                    try:
                        readers = [socket.create_connection(("127.0.0.1", o), timeout=5).makefile("r", newline="\r\n")
                                   for o in outs]
                    except OSError:
                        time.sleep(0.1)
                tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                body = lambda pos: h.gga(*pos)[1:].split("*")[0]
                for _ in range(3):
                    tx.sendto((tagged("GP0001", body(a)) + tagged("GP0002", body(b))).encode(), ("127.0.0.1", udp))
                    time.sleep(0.3)
                for reader, expect in zip(readers, (da, db)):
                    line = h.read_until(reader, lambda l: l.startswith("$SDDPT,") and not l.startswith("$SDDPT,,"))
                    self.assertAlmostEqual(float(line.split(",")[1]), expect, delta=h.imo_tolerance_m(expect))
                for r in readers:
                    r.close()
                tx.close()
                self.assertIsNone(p.poll())
            finally:
                p.terminate()
                p.wait(10)


if __name__ == "__main__":
    unittest.main()
