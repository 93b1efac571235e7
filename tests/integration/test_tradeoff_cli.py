"""echotwin tradeoff end to end (issue 6): the real binary on the embedded scene prints one table row
per level with the documented columns; L3 is the reference (its error against itself is zero by
construction of the table, so a change that compares against anything else shows here); L1, the
mean envelope, lies within 4 dB RMS of L3's mean; every level's detected depth is within IMO accuracy
of the geometric truth; and L1 is faster than L3 (L3 sums 20000 scatterers per ping: a factor of
hundreds, so the order cannot flip on a loaded machine; the figures themselves go to
docs/performance.md, not into a test).
"""

import math
import os
import subprocess
import unittest

BIN = os.environ.get("ECHOTWIN_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "build", "release", "bin"))
EXE = os.path.join(BIN, "echotwin")

COLUMNS = ["level", "pings/s (one core)", "envelope RMS vs L3 (dB)", "detection bias vs L3 (cm)",
           "bias vs truth (cm)", "spread (cm)", "detected"]


def source_level_db(power_w, beam_width_deg, efficiency=0.5):
    """SL = 170.8 + 10 log P + 10 log eta + DI, DI = 20 log ka of the piston whose one-way -3 dB full
    width is given (ka sin(width / 2) = 1.6137), acoustics.md §1.1 and §1.4; 0.06 dB covers the
    printed rounding and the 1.6137's four digits."""
    ka = 1.6137 / math.sin(math.radians(beam_width_deg) / 2)
    return 170.8 + 10 * math.log10(power_w) + 10 * math.log10(efficiency) + 20 * math.log10(ka)


def sl_db(first_line):
    return float(first_line.split(" deg, SL ")[1].split(" dB")[0])


def run(*args):
    return subprocess.run([EXE, "tradeoff", *args], capture_output=True, text=True, timeout=300)


def table(out):
    lines = [l for l in out.splitlines() if l.startswith("|")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = [[c.strip() for c in l.strip("|").split("|")] for l in lines[2:]]
    return header, rows


class Tradeoff(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.r = run("--pings", "200")

    def test_table_has_the_documented_columns_and_every_level(self):
        self.assertEqual(self.r.returncode, 0, self.r.stderr)
        header, rows = table(self.r.stdout)
        self.assertEqual(header, COLUMNS)
        levels = [r[0] for r in rows]
        self.assertEqual(levels[-3:], ["L1", "L2", "L3"])
        self.assertIn(levels[0], ("L0", "L1"))  # L0 when the seed's image engine is linked
        for r in rows:
            self.assertEqual(len(r), len(COLUMNS), r)
        # The stated scene: first line names it, its depth, sediment, sounder and ping counts.
        first = self.r.stdout.splitlines()[0]
        self.assertTrue(first.startswith("scene: "), first)
        self.assertIn("depth below transducer", first)
        self.assertIn("200 pings (L3: 40)", first)

    def test_levels_are_ordered_sensibly(self):
        header, rows = table(self.r.stdout)
        by = {r[0]: dict(zip(header, r)) for r in rows}
        l1, l2, l3 = by["L1"], by["L2"], by["L3"]
        # L3 against itself.
        self.assertEqual(float(l3["envelope RMS vs L3 (dB)"]), 0.0)
        self.assertEqual(float(l3["detection bias vs L3 (cm)"]), 0.0)
        # L1 is L3's expectation (core/echo/engine.hpp): its mean envelope agrees within 4 dB RMS
        # over the bottom echo (docs/performance.md: 2.7 dB, part of it L3's own 40-ping speckle
        # and its intensity-domain smoothing); a broken kernel or TVG is off by far more.
        self.assertLess(float(l1["envelope RMS vs L3 (dB)"]), 4.0)
        self.assertGreater(float(l2["envelope RMS vs L3 (dB)"]), 0.0)
        # Speed order only (see the docstring).
        self.assertGreater(float(l1["pings/s (one core)"]), float(l3["pings/s (one core)"]))
        # Depth from the first line; every level detects nearly every ping, within IMO accuracy.
        first = self.r.stdout.splitlines()[0]
        depth = float(first.split("depth below transducer ")[1].split(" m")[0])
        range_m = float(first.split(" ms, range ")[1].split(" m")[0])
        tol_cm = 100 * (0.5 if range_m <= 20.0 else 0.025 * depth)  # IMO MSC.74(69) Annex 4
        for name in ("L1", "L2", "L3"):
            n = 40 if name == "L3" else 200
            self.assertGreaterEqual(int(by[name]["detected"]), n - 2, name)
            self.assertLess(abs(float(by[name]["bias vs truth (cm)"])), tol_cm, name)

    def test_the_channel_is_the_scenes(self):
        # The embedded scene names no beam width: its first channel (50 kHz) has the per-frequency
        # default 30 deg and the source level of 1 kW, efficiency 0.5 and that beam's directivity,
        # 170.8 + 30 - 3.0 + DI = 213.7 dB (docs/model.md "Receiver"), not a channel of tradeoff's own.
        first = self.r.stdout.splitlines()[0]
        self.assertIn("50.00 kHz, 30.00 deg, SL ", first)
        self.assertAlmostEqual(sl_db(first), source_level_db(1000, 30), delta=0.06)
        # A scene's own channel table reaches it: 20 deg and 500 W at 50 kHz.
        import json
        import tempfile
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "s.json")
            with open(path, "w") as f:
                json.dump({"schema": "echotwin.scene/1", "charts": [{"kind": "builtin"}],
                           "phenomena": {"channels": [{"frequency_hz": 50000, "beam_width_deg": 20,
                                                       "transmit_power_w": 500}]}}, f)
            r = run("--scene", path, "--pings", "20")
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("50.00 kHz, 20.00 deg, SL ", r.stdout.splitlines()[0])
            self.assertAlmostEqual(sl_db(r.stdout.splitlines()[0]), source_level_db(500, 20), delta=0.06)

    def test_bad_arguments_are_refused(self):
        r = run("--pings", "1")
        self.assertNotEqual(r.returncode, 0)
        self.assertTrue(r.stderr.strip(), r)


TESTS = os.environ.get("ECHOTWIN_TESTS", os.path.join(os.path.dirname(__file__), ".."))
RECORDING = os.path.join(TESTS, "data", "echo", "ek60_hac2015_38k_stats.json")
RECORDING_COLUMNS = ["-10 dB thickness vs recording (m)", "peak below pick vs recording (m)",
                     "layer speckle std vs recording (dB)"]


def value_and_error(cell):
    """'0.682 (-0.097)' -> (0.682, -0.097)."""
    v, e = cell.split(" (")
    return float(v), float(e.rstrip(")"))


class AgainstTheRecording(unittest.TestCase):
    """The second reference (docs/performance.md "Trade-off table"): with --recording each level's
    error against the real EK60 recording's statistics, in the recording's sounder scene."""

    def test_each_level_against_the_recording(self):
        import json
        with open(RECORDING) as f:
            rec = json.load(f)
        r = run("--pings", "20", "--recording", RECORDING)
        self.assertEqual(r.returncode, 0, r.stderr)
        header, rows = table(r.stdout)
        self.assertEqual(header, COLUMNS + RECORDING_COLUMNS)
        by = {row[0]: dict(zip(header, row)) for row in rows}
        if "L0" in by:
            self.assertEqual([by["L0"][c] for c in RECORDING_COLUMNS], ["–"] * 3)
        self.assertIn("no layer", by["L1"][RECORDING_COLUMNS[2]])
        keys = ["thickness_10db_median_m", "peak_below_pick_median_m", "speckle_std_db"]
        for level in ("L1", "L2", "L3"):
            for col, key in zip(RECORDING_COLUMNS, keys):
                if level == "L1" and key == "speckle_std_db":
                    continue
                v, e = value_and_error(by[level][col])
                # The error is model - recording (each printed to 0.001: 0.0015 covers both roundings).
                self.assertAlmostEqual(e, v - rec[key], delta=0.0015, msg=(level, col))
        for level in ("L2", "L3"):
            # What docs/model.md "Echo engine calibration" holds L2 and L3 to: the bottom echo's
            # -10 dB thickness inside the recording's inter-quartile range; a layer's speckle within
            # 1 dB of the recording's 6.08 dB (fully developed speckle: 5.57 dB; the recording's own
            # spread over its 315 pings and the EK60's processing are not modelled).
            thick, _ = value_and_error(by[level][RECORDING_COLUMNS[0]])
            self.assertGreaterEqual(thick, rec["thickness_10db_q25_m"], level)
            self.assertLessEqual(thick, rec["thickness_10db_q75_m"], level)
            std, _ = value_and_error(by[level][RECORDING_COLUMNS[2]])
            self.assertAlmostEqual(std, rec["speckle_std_db"], delta=1.0, msg=level)

    def test_a_bad_recording_file_is_refused_naming_it(self):
        import tempfile
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "stats.json")
            with open(path, "w") as f:
                f.write('{"thickness_10db_median_m": 0.7}')
            r = run("--pings", "20", "--recording", path)
            self.assertEqual(r.returncode, 2, r)
            self.assertIn(path, r.stderr)
            self.assertIn("thickness_10db_q25_m", r.stderr)
            self.assertEqual(r.stdout, "", "nothing measured for a bad file")


if __name__ == "__main__":
    unittest.main()
