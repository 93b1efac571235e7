"""Many ships: /metrics?ship= and /api/state?ship= reach any ship of the daemon (by id or index),
ship 0 without it; an unknown ship is a 404 (docs/operations.md "Many ships"). The load benchmark
(bench/daemon_load.cpp) reads every ship's drops this way."""

import json
import os
import socket
import subprocess
import tempfile
import time
import unittest
import urllib.error
import urllib.request

import echotwin_harness as h


class ShipQuery(unittest.TestCase):
    def test_state_and_metrics_per_ship(self):
        ins = [h.free_port(socket.SOCK_DGRAM), h.free_port(socket.SOCK_DGRAM)]
        http = h.free_port()
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "fleet.json")
            with open(cfg, "w") as f:
                json.dump({"schema": "echotwin.daemon/1", "http": "127.0.0.1:%d" % http,
                           "ships": [{"id": "alpha", "nmea_in": "udp://127.0.0.1:%d" % ins[0], "nmea_out": [],
                                      "echogram_out": []},
                                     {"id": "bravo", "nmea_in": "udp://127.0.0.1:%d" % ins[1], "nmea_out": [],
                                      "echogram_out": []}]}, f)
            p = subprocess.Popen([os.path.join(h.BIN, "echotwind"), "--config", cfg, "--log-level", "warn"],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
            get = lambda path: urllib.request.urlopen("http://127.0.0.1:%d%s" % (http, path), timeout=5).read().decode()
            try:
                deadline = time.time() + 20
                while True:
                    try:
                        get("/api/state")
                        break
                    except OSError:
                        self.assertLess(time.time(), deadline, "echotwind did not come up")
                        time.sleep(0.05)
                tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                tx.sendto((h.gga(50.102, -10.104) + h.hdt(77.0)).encode(), ("127.0.0.1", ins[1]))
                deadline = time.time() + 10
                while json.loads(get("/api/state?ship=bravo"))["lat_deg"] is None:
                    self.assertLess(time.time(), deadline, "bravo never got its position")
                    time.sleep(0.05)
                for q in ("bravo", "1"):
                    s = json.loads(get("/api/state?ship=" + q))
                    self.assertAlmostEqual(s["lat_deg"], 50.102, delta=1e-6)
                    self.assertAlmostEqual(s["heading_deg"], 77.0, delta=1e-6)
                for path in ("/api/state", "/api/state?ship=alpha", "/api/state?ship=0"):
                    self.assertIsNone(json.loads(get(path))["lat_deg"], path)

                def metric(path, name):
                    for line in get(path).splitlines():
                        if line.startswith(name + " "):
                            return float(line.split()[1])
                    self.fail("%s has no %s" % (path, name))
                self.assertEqual(metric("/metrics?ship=bravo", "echotwin_input_datagrams_total"), 1)
                self.assertEqual(metric("/metrics?ship=1", "echotwin_input_sentences_accepted_total"), 2)
                self.assertEqual(metric("/metrics", 'echotwin_input_datagrams_total{ship="alpha"}'), 0)
                self.assertEqual(metric("/metrics", 'echotwin_input_datagrams_total{ship="bravo"}'), 1)
                self.assertEqual(metric("/metrics?ship=alpha", "echotwin_input_datagrams_total"), 0)
                for path in ("/metrics?ship=zulu", "/api/state?ship=2"):
                    with self.assertRaises(urllib.error.HTTPError) as e:
                        get(path)
                    self.assertEqual(e.exception.code, 404, path)
                    self.assertIn("no ship", json.loads(e.exception.read())["error"])
                tx.close()
                self.assertIsNone(p.poll())
            finally:
                p.terminate()
                p.wait(10)


if __name__ == "__main__":
    unittest.main()
