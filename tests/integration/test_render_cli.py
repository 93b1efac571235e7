"""echotwin render end to end: the real binary on the seed-figure scenes. Same scene, input and seed give
byte-identical PNG, CSV and samples; another seed gives other pictures; the CSV and samples files have
the documented columns, one row per ping; the L0 depth follows the chart and the roll (D / cos(roll));
bad arguments are refused with a non-zero exit and a message.
"""

import csv
import math
import os
import subprocess
import tempfile
import unittest

BIN = os.environ.get("ECHOTWIN_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "build", "release", "bin"))
TESTS = os.environ.get("ECHOTWIN_TESTS", os.path.join(os.path.dirname(__file__), ".."))
EXE = os.path.join(BIN, "echotwin")
SCENES = os.path.join(TESTS, "..", "scenes")


def render(tmp, tag, scene, pings, *extra, fidelity="L0"):
    out = {k: os.path.join(tmp, "%s.%s" % (tag, k)) for k in ("png", "csv", "samples")}
    r = subprocess.run([EXE, "render", "--scene", os.path.join(SCENES, scene), "--pings", str(pings), "--fidelity", fidelity,
                        "--png", out["png"], "--csv", out["csv"], "--samples", out["samples"], *extra],
                       capture_output=True, text=True, timeout=120)
    return r, out


def read(path):
    with open(path, "rb") as f:
        return f.read()


class Render(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self.tmp.cleanup)

    def test_same_seed_same_bytes_other_seed_other_picture(self):
        a, fa = render(self.tmp.name, "a", "seed_fig15_fish_reverberation.json", 120, "--seed", "7")
        b, fb = render(self.tmp.name, "b", "seed_fig15_fish_reverberation.json", 120, "--seed", "7")
        c, fc = render(self.tmp.name, "c", "seed_fig15_fish_reverberation.json", 120, "--seed", "8")
        for r in (a, b, c):
            self.assertEqual(r.returncode, 0, r.stderr)
        for k in ("png", "csv", "samples"):
            self.assertEqual(read(fa[k]), read(fb[k]), k)
        self.assertNotEqual(read(fa["png"]), read(fc["png"]))
        self.assertNotEqual(read(fa["samples"]), read(fc["samples"]))
        self.assertEqual(read(fa["png"])[:8], b"\x89PNG\r\n\x1a\n")

    def test_columns_rows_and_depth_of_a_stationary_ship(self):
        r, f = render(self.tmp.name, "s", "seed_fig06_stationary.json", 50)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(f["csv"]) as fh:
            rows = list(csv.DictReader(fh))
        self.assertEqual(list(rows[0].keys()),
                         ["ping", "t_s", "true_depth_below_transducer_m", "detected_depth_below_transducer_m", "confidence",
                          "sediment"])
        self.assertEqual([int(x["ping"]) for x in rows], list(range(50)))
        times = [float(x["t_s"]) for x in rows]
        self.assertTrue(all(t1 > t0 for t0, t1 in zip(times, times[1:])))
        # IMO: >= 12 pings/min on the 200 m scale.
        self.assertLessEqual(times[1] - times[0], 5.0)
        # 100 m of water as the device measures it: scaled by its 1500 m/s setting over the scene's
        # true sound speed (Mackenzie at the scene's water, or 1500 m/s), the same on every ping.
        d0 = float(rows[0]["true_depth_below_transducer_m"])
        self.assertLess(abs(d0 - 100.0), 1.5)
        for x in rows:
            self.assertEqual(float(x["true_depth_below_transducer_m"]), d0)
            if x["detected_depth_below_transducer_m"]:  # with bottom detection in the build
                self.assertLess(abs(float(x["detected_depth_below_transducer_m"]) - 100.0), 2.5)  # IMO 2.5 % of depth
        with open(f["samples"]) as fh:
            srows = [line.rstrip("\n").split(",") for line in fh]
        self.assertEqual(len(srows), 50)
        for i, row in enumerate(srows):
            self.assertEqual(int(row[0]), i)
            self.assertEqual(len(row), 3 + 1000)  # samples_per_ping defaults to 1000
            self.assertAlmostEqual(float(row[2]) * 1000, 200.0, places=3)
            self.assertTrue(all(math.isfinite(float(v)) for v in row[3:]))

    def test_rolling_input_reads_d_over_cos_roll(self):
        log = os.path.join(self.tmp.name, "roll.nmea")

        def nmea(body):
            cs = 0
            for ch in body:
                cs ^= ord(ch)
            return "$%s*%02X" % (body, cs)

        with open(log, "w") as fh:
            for t in range(30):
                fh.write(nmea("GPRMC,1200%02d.00,A,5006.0000,N,01006.6000,W,0.0,90.0,150524,,,A" % t) + "\n")
                fh.write(nmea("HEHDT,90.0,T") + "\n")
                fh.write(nmea("YXXDR,A,10.0,D,ROLL") + "\n")
        r, f = render(self.tmp.name, "r", "seed_fig06_rolling.json", 20, "--input", log)
        self.assertEqual(r.returncode, 0, r.stderr)
        s, fs = render(self.tmp.name, "s", "seed_fig06_stationary.json", 1)
        self.assertEqual(s.returncode, 0, s.stderr)
        with open(fs["csv"]) as fh:
            upright = float(list(csv.DictReader(fh))[0]["true_depth_below_transducer_m"])
        with open(f["csv"]) as fh:
            rows = list(csv.DictReader(fh))
        self.assertEqual(len(rows), 20)
        for x in rows[2:]:
            self.assertAlmostEqual(float(x["true_depth_below_transducer_m"]), upright / math.cos(math.radians(10.0)), places=2)

    def test_every_seed_figure_scene_renders(self):
        names = sorted(n for n in os.listdir(SCENES) if n.startswith("seed_fig") and n.endswith(".json"))
        self.assertGreaterEqual(len(names), 20)
        for n in names:
            if n == "seed_fig06_rolling.json":
                continue  # needs its input
            r, f = render(self.tmp.name, "x", n, 5)
            self.assertEqual(r.returncode, 0, n + ": " + r.stderr)

    def test_other_levels_render_or_say_they_are_not_available(self):
        r, f = render(self.tmp.name, "l1", "seed_fig12_gain6.json", 10, fidelity="L1")
        if r.returncode != 0:
            self.assertIn("not available", r.stderr)
            self.assertFalse(os.path.exists(f["png"]))
        else:
            self.assertEqual(read(f["png"])[:4], b"\x89PNG")

    def test_bad_arguments_are_refused(self):
        for extra, word in ((["--fidelity", "L7"], "fidelity"),):
            r = subprocess.run([EXE, "render", "--scene", os.path.join(SCENES, "seed_fig12_gain6.json"), "--pings", "5",
                                "--png", os.path.join(self.tmp.name, "x.png"), *extra], capture_output=True, text=True)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn(word, r.stderr)
        r = subprocess.run([EXE, "render", "--scene", os.path.join(SCENES, "seed_fig12_gain6.json"), "--pings", "0",
                            "--fidelity", "L0", "--png", os.path.join(self.tmp.name, "x.png")], capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("--pings", r.stderr)
        bad = os.path.join(self.tmp.name, "bad.json")
        with open(bad, "w") as fh:
            fh.write('{"schema":"echotwin.scene/1","device":{"gain":12}}')
        r = subprocess.run([EXE, "render", "--scene", bad, "--pings", "5", "--fidelity", "L0",
                            "--png", os.path.join(self.tmp.name, "x.png")], capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("/device/gain", r.stderr)


if __name__ == "__main__":
    unittest.main()
