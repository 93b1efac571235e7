"""Issue 5: `echotwin chart depth|info` on the shared chart fixtures, and scene load errors that
stop the daemon with the path and the reason."""

import csv
import json
import os
import subprocess
import tempfile
import unittest

import echotwin_harness as h

DATA = os.path.join(h.TESTS, "data", "charts")
ECHOTWIN = os.path.join(h.BIN, "echotwin")


def run(*args):
    return subprocess.run([ECHOTWIN] + list(args), capture_output=True, text=True, timeout=60)


def rows():
    with open(os.path.join(DATA, "expected_queries.csv")) as f:
        return list(csv.DictReader(f))


class ChartCli(unittest.TestCase):
    def depth_lines(self, chart):
        at = []
        for r in rows():
            at += ["--at", "%s,%s" % (r["lat_deg"], r["lon_deg"])]
        p = run("chart", "depth", "--chart", chart, *at)
        self.assertEqual(p.returncode, 0, p.stderr)
        out = [json.loads(l) for l in p.stdout.splitlines()]
        self.assertEqual(len(out), len(rows()))
        return out

    def test_s57_bands_match_expected_queries(self):
        for r, o in zip(rows(), self.depth_lines(os.path.join(DATA, "ZZ5ECHO1.000"))):
            self.assertEqual(set(o), {"lat_deg", "lon_deg", "depth_m", "band_m", "sediment", "slope_deg", "source"})
            if not r["depare_min_drval1_m"]:
                self.assertIsNone(o["depth_m"], r["note"])
                self.assertIsNone(o["band_m"])
                continue
            lo, hi = float(r["depare_min_drval1_m"]), float(r["depare_drval2_m"])
            self.assertEqual(o["band_m"], [lo, hi], r["note"])
            self.assertTrue(lo <= o["depth_m"] <= hi, r["note"])
            self.assertEqual(o["source"], "ZZ5ECHO1.000")

    def test_rasters_match_expected_queries(self):
        for column, chart in (("tif_elev_m", "bathy_synth_wgs84.tif"),
                              ("nc_elev_m", 'NETCDF:"%s":elevation' % os.path.join(DATA, "bathy_synth_gebco_style.nc")),
                              ("bag_elev_m", "bathy_synth_utm29n.bag")):
            path = chart if chart.startswith("NETCDF") else os.path.join(DATA, chart)
            for r, o in zip(rows(), self.depth_lines(path)):
                if not r[column]:
                    self.assertIsNone(o["depth_m"], (chart, r["note"]))
                    continue
                self.assertAlmostEqual(o["depth_m"], -float(r[column]), delta=0.005 + 1e-9, msg=(chart, r["note"]))
                self.assertIsNone(o["band_m"])

    def test_stack_priority_and_builtin(self):
        p = run("chart", "depth", "--chart", os.path.join(DATA, "ZZ5ECHO1.000"), "--chart", "builtin",
                "--at", "50.01,-9.985", "--at", "50.03,-9.99")
        self.assertEqual(p.returncode, 0, p.stderr)
        a, b = [json.loads(l) for l in p.stdout.splitlines()]
        self.assertEqual(a["source"], "ZZ5ECHO1.000")
        self.assertEqual(a["sediment"], "rock")
        self.assertEqual(b["source"], "builtin")  # outside the cell, the next source answers

    def test_info(self):
        p = run("chart", "info", os.path.join(DATA, "ZZ5ECHO1.000"))
        self.assertEqual(p.returncode, 0, p.stderr)
        j = json.loads(p.stdout)
        layers = {l["name"]: l for l in j["layers"]}
        self.assertEqual(layers["DEPARE"]["features"], 4)
        self.assertEqual(layers["SOUNDG"]["features"], 1)   # one multipoint feature ...
        self.assertEqual(layers["SOUNDG"]["soundings"], 6)  # ... holding the six soundings
        self.assertIsNotNone(layers["SBDARE"]["used_for"])
        self.assertIsNone(layers["M_COVR"]["used_for"])
        self.assertEqual(j["dsid"]["DSPM_SDAT"], "23")
        p = run("chart", "info", os.path.join(DATA, "bathy_synth_utm29n.bag"))
        j = json.loads(p.stdout)
        self.assertEqual(j["horizontal_crs"], "EPSG:32629")
        self.assertIn("UTM zone 29N", j["crs"])
        self.assertEqual(j["size"], [73, 112])
        self.assertEqual(len(j["bands"]), 2)

    def test_errors_exit_non_zero_with_path_and_reason(self):
        for chart, reason in ((os.path.join(DATA, "derived", "no_crs.asc"), "no CRS"),
                              (os.path.join(DATA, "derived", "ZZ5NODEP.000"), "no depth areas"),
                              (os.path.join(DATA, "nothere.tif"), "no such file")):
            p = run("chart", "depth", "--chart", chart, "--at", "50.01,-9.99")
            self.assertNotEqual(p.returncode, 0)
            self.assertIn(chart, p.stderr)
            self.assertIn(reason, p.stderr)
        p = run("chart", "depth", "--chart", "builtin", "--at", "50.01;-9.99")
        self.assertNotEqual(p.returncode, 0)

    def test_daemon_refuses_a_scene_with_a_broken_chart(self):
        with tempfile.TemporaryDirectory() as tmp:
            scene = os.path.join(tmp, "broken.json")
            with open(scene, "w") as f:
                json.dump({"schema": "echotwin.scene/1", "charts": [{"kind": "s57", "path": "missing/ZZ0.000"}]}, f)
            p = subprocess.run([os.path.join(h.BIN, "echotwind"), "--scene", scene, "--nmea-in", "udp://127.0.0.1:0",
                                "--nmea-out", "tcp://127.0.0.1:0", "--http", "127.0.0.1:0"],
                               capture_output=True, text=True, timeout=30)
            self.assertNotEqual(p.returncode, 0)
            msg = p.stdout + p.stderr
            self.assertIn("broken.json", msg)
            self.assertIn("/charts/0/path", msg)
            self.assertIn("no such file", msg)


if __name__ == "__main__":
    unittest.main()
