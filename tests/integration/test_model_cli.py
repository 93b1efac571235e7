"""echotwin model backscatter | sediments | plot, end to end: the real binary, its CSV/JSON/SVG output,
and its refusal of bad arguments (exit status non-zero, a message naming the argument and the range).

The numbers checked are the golden values of ../shared/reference/jackson-model.md §7 (seed fine sand,
38 kHz, printed to 0.001 dB) and the table method's promised 0.05 dB against exact.
"""

import csv
import io
import json
import math
import os
import subprocess
import tempfile
import unittest
import xml.etree.ElementTree as ET

BIN = os.environ.get("ECHOTWIN_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "build", "release", "bin"))
EXE = os.path.join(BIN, "echotwin")

SEED_FINE_SAND = "rho=1.615902,nu=1.139692,delta=0.01610051,sigma2=0.002,gamma=3.25,w2_cm4=0.0035"


def run(*args, timeout=60):
    return subprocess.run([EXE, "model", *args], capture_output=True, text=True, timeout=timeout)


def rows(out):
    return list(csv.DictReader(io.StringIO(out)))


class Backscatter(unittest.TestCase):
    def test_golden_values_via_params(self):
        r = run("backscatter", "--params", SEED_FINE_SAND, "--frequency-hz", "38000", "--grazing-deg", "10,30,60,85")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout.splitlines()[0], "grazing_deg,sb_db,interface_db,volume_db")
        got = {float(x["grazing_deg"]): float(x["sb_db"]) for x in rows(r.stdout)}
        for g, sb in {10: -36.448, 30: -24.936, 60: -22.009, 85: -7.261}.items():
            self.assertAlmostEqual(got[g], sb, delta=0.0005 + 1e-9, msg=g)
        # interface + volume add up to the total.
        for x in rows(r.stdout):
            total = 10 ** (float(x["interface_db"]) / 10) + 10 ** (float(x["volume_db"]) / 10)
            self.assertAlmostEqual(10 * math.log10(total), float(x["sb_db"]), delta=1e-5)

    def test_ranges_and_no_return(self):
        r = run("backscatter", "--sediment", "clay", "--frequency-hz", "50000", "--grazing-deg", "0,1:3:1,88:90:0.5")
        self.assertEqual(r.returncode, 0, r.stderr)
        got = rows(r.stdout)
        self.assertEqual([float(x["grazing_deg"]) for x in got], [0, 1, 2, 3, 88, 88.5, 89, 89.5, 90])
        # 0 deg: no return, explicitly empty fields rather than a number.
        self.assertEqual((got[0]["sb_db"], got[0]["interface_db"], got[0]["volume_db"]), ("", "", ""))
        for x in got[1:]:
            self.assertTrue(math.isfinite(float(x["sb_db"])))
        # S_b rises towards normal incidence.
        self.assertLess(float(got[1]["sb_db"]), float(got[-1]["sb_db"]))

    def test_table_within_budget_of_exact(self):
        angles = "0.01:0.2:0.01,0.5:90:0.37"
        ex = run("backscatter", "--sediment", "rock", "--frequency-hz", "200000", "--grazing-deg", angles, "--method", "exact")
        tb = run("backscatter", "--sediment", "rock", "--frequency-hz", "200000", "--grazing-deg", angles, "--method", "table")
        self.assertEqual(ex.returncode, 0, ex.stderr)
        self.assertEqual(tb.returncode, 0, tb.stderr)
        a, b = rows(ex.stdout), rows(tb.stdout)
        self.assertEqual(len(a), len(b))
        self.assertGreater(len(a), 200)
        worst = max(abs(float(x["sb_db"]) - float(y["sb_db"])) for x, y in zip(a, b))
        self.assertLess(worst, 0.05)

    def test_json_and_aliases(self):
        r = run("backscatter", "--sediment", "open sand", "--frequency-hz", "38000", "--grazing-deg", "0,45", "--format", "json")
        self.assertEqual(r.returncode, 0, r.stderr)
        j = json.loads(r.stdout)
        self.assertEqual(j["sediment"], "coarse-sand")
        self.assertEqual(j["params"]["gamma"], 3.25)
        self.assertFalse(j["points"][0]["has_return"])
        self.assertIsNone(j["points"][0]["sb_db"])
        self.assertTrue(j["points"][1]["has_return"])
        self.assertLess(j["points"][1]["sb_db"], 0)
        mucky = run("backscatter", "--sediment", "mucky", "--frequency-hz", "38000", "--grazing-deg", "45")
        silt = run("backscatter", "--sediment", "silt", "--frequency-hz", "38000", "--grazing-deg", "45")
        self.assertEqual(mucky.stdout, silt.stdout)

    def test_sound_speed_changes_the_answer(self):
        a = run("backscatter", "--sediment", "fine-sand", "--frequency-hz", "38000", "--grazing-deg", "30")
        b = run("backscatter", "--sediment", "fine-sand", "--frequency-hz", "38000", "--grazing-deg", "30", "--sound-speed-mps", "1450")
        self.assertEqual(b.returncode, 0, b.stderr)
        self.assertNotEqual(rows(a.stdout)[0]["sb_db"], rows(b.stdout)[0]["sb_db"])


class BadArguments(unittest.TestCase):
    def refused(self, args, *needles):
        r = run("backscatter", *args)
        self.assertNotEqual(r.returncode, 0, r.stdout)
        self.assertEqual(r.stdout, "")
        for n in needles:
            self.assertIn(n, r.stderr)
        return r

    def test_unknown_sediment(self):
        self.refused(["--sediment", "moon-dust", "--frequency-hz", "38000", "--grazing-deg", "30"], "--sediment", "moon-dust", "rock")

    def test_gamma_outside_2_4(self):
        for g in ("2", "4", "4.5", "1.9"):
            p = SEED_FINE_SAND.replace("gamma=3.25", "gamma=" + g)
            self.refused(["--params", p, "--frequency-hz", "38000", "--grazing-deg", "30"], "gamma", "2 < gamma < 4")

    def test_negative_zero_and_nan_frequency(self):
        for f in ("-38000", "0", "nan", "inf", "38kHz"):
            self.refused(["--sediment", "clay", "--frequency-hz", f, "--grazing-deg", "30"], "--frequency-hz", "100 <= frequency_hz <= 1e7")

    def test_nan_parameters(self):
        p = SEED_FINE_SAND.replace("delta=0.01610051", "delta=nan")
        self.refused(["--params", p, "--frequency-hz", "38000", "--grazing-deg", "30"], "delta", "0 <= delta <= 1")
        self.refused(["--params", "rho=2", "--frequency-hz", "38000", "--grazing-deg", "30"], "missing")
        self.refused(["--params", SEED_FINE_SAND + ",colour=red", "--frequency-hz", "38000", "--grazing-deg", "30"], "unknown key")

    def test_angles_outside_0_90(self):
        for a in ("95", "-1", "nan", "0:100:10", "10:20:0", "abc", "1:2"):
            self.refused(["--sediment", "clay", "--frequency-hz", "38000", "--grazing-deg", a], "--grazing-deg", "[0, 90]")

    def test_sound_speed_range(self):
        self.refused(["--sediment", "clay", "--frequency-hz", "38000", "--grazing-deg", "30", "--sound-speed-mps", "300"],
                     "--sound-speed-mps", "1000 <= sound_speed_mps <= 2000")

    def test_sediment_and_params_are_exclusive(self):
        self.refused(["--sediment", "clay", "--params", SEED_FINE_SAND, "--frequency-hz", "38000", "--grazing-deg", "30"], "exactly one")
        self.refused(["--frequency-hz", "38000", "--grazing-deg", "30"], "exactly one")


class Sediments(unittest.TestCase):
    def test_catalogue_lists_every_parameter(self):
        r = run("sediments")
        self.assertEqual(r.returncode, 0, r.stderr)
        got = {x["name"]: x for x in rows(r.stdout)}
        for n in ("rock", "sand-gravel", "very-coarse-sand", "coarse-sand", "medium-sand", "fine-sand", "silt", "clay"):
            self.assertIn(n, got)
            for k in ("rho", "nu", "delta", "sigma2", "gamma", "w2_cm4"):
                self.assertTrue(math.isfinite(float(got[n][k])), (n, k))
        self.assertIn("open-sand", got["coarse-sand"]["aliases"])
        self.assertIn("mucky", got["silt"]["aliases"])
        self.assertEqual(got["seed-open-sand"]["nu"], "1.227800")  # Table 3 as printed
        self.assertEqual(got["coarse-sand"]["nu"], "1.277800")     # the regression
        self.assertGreaterEqual(sum(1 for x in got.values() if x["catalogue"] == "apl"), 24)
        j = json.loads(run("sediments", "--format", "json").stdout)
        self.assertEqual(len(j), len(got))


class Plot(unittest.TestCase):
    def test_svg_has_axes_labels_legend_and_one_curve_per_sediment(self):
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "fig8.svg")
            r = run("plot", "--frequency-hz", "38000", "--svg", out)
            self.assertEqual(r.returncode, 0, r.stderr)
            root = ET.parse(out).getroot()
            ns = "{http://www.w3.org/2000/svg}"
            curves = root.findall(ns + "polyline")
            self.assertEqual(len(curves), 8)
            texts = [t.text or "" for t in root.iter(ns + "text")]
            self.assertIn("grazing angle (deg)", texts)
            self.assertIn("S_b (dB)", texts)
            for n in ("rock", "clay", "fine-sand"):
                self.assertIn(n, texts)
            # Every point is a finite coordinate inside the canvas.
            for c in curves:
                pts = [tuple(map(float, p.split(","))) for p in c.get("points").split()]
                self.assertEqual(len(pts), 359)
                for x, y in pts:
                    self.assertTrue(0 <= x <= 900 and 0 <= y <= 600)
            # Rock lies above clay at 60 deg (the seed's Fig. 8 ordering): smaller SVG y is higher.
            by = {c.get("data-sediment"): [tuple(map(float, p.split(","))) for p in c.get("points").split()] for c in curves}
            i60 = 60 * 4 - 2
            self.assertLess(by["rock"][i60][1], by["clay"][i60][1])

    def test_bad_plot_arguments(self):
        with tempfile.TemporaryDirectory() as d:
            r = run("plot", "--frequency-hz", "-1", "--svg", os.path.join(d, "x.svg"))
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("--frequency-hz", r.stderr)
            r = run("plot", "--frequency-hz", "38000", "--svg", os.path.join(d, "no", "such", "dir.svg"))
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("--svg", r.stderr)
            r = run("plot", "--frequency-hz", "38000", "--svg", os.path.join(d, "x.svg"), "--catalogue", "martian")
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("--catalogue", r.stderr)


if __name__ == "__main__":
    unittest.main()
