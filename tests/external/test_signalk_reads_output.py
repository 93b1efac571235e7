"""Issue 7: the Signal K project's NMEA 0183 parser (@signalk/nmea0183-signalk from npm, version
pinned in tests/external/package-lock.json, created with validateChecksum: true) reads the daemon's
live TCP NMEA output (signalk_parse.js connects to the port itself) and produces the Signal K depth
paths: environment.depth.belowTransducer (DPT, DBT), belowSurface (DBS), belowKeel (DPT, DBK) and
transducerToKeel (DPT's negative offset), against the documented synthetic world; with no position
yet the same paths carry null, not a number.

The pinned package is installed with `npm ci` into tests/external/node_modules (gitignored) when it
is missing or older than the lock file.
"""

import json
import os
import shutil
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "integration"))
import echotwin_harness as h  # noqa: E402

HERE = os.path.join(h.TESTS, "external")
SCRIPT = os.path.join(HERE, "signalk_parse.js")


def npm_ci():
    marker = os.path.join(HERE, "node_modules", "@signalk", "nmea0183-signalk", "package.json")
    lock = os.path.join(HERE, "package-lock.json")
    if os.path.exists(marker) and os.path.getmtime(marker) >= os.path.getmtime(lock):
        return
    subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=HERE, check=True, timeout=240)
    os.utime(marker)


def parse_live(d, count, timeout_s=20):
    r = subprocess.run(["node", SCRIPT, "tcp://127.0.0.1:%d" % d.tcp_port, str(count), str(timeout_s)],
                       capture_output=True, timeout=timeout_s + 30)
    if r.returncode != 0:
        raise AssertionError("signalk_parse.js failed: %s" % r.stderr.decode(errors="replace"))
    return [json.loads(l) for l in r.stdout.decode().splitlines()]


def parse_stdin(lines):
    r = subprocess.run(["node", SCRIPT], input="".join(lines).encode(), capture_output=True, timeout=60, check=True)
    return [json.loads(l) for l in r.stdout.decode().splitlines()]


def values(result):
    """{path: value} of one parsed sentence's delta."""
    out = {}
    for u in result["delta"]["updates"]:
        for v in u["values"]:
            out[v["path"]] = v["value"]
    return out


class SignalK(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        for tool in ("node", "npm"):
            if not shutil.which(tool):
                raise AssertionError("%s is not installed (scripts/setup)" % tool)
        npm_ci()

    def test_depth_paths_match_the_world_and_the_transducer_geometry(self):
        lat, lon = h.to_geo(2000, -2500)
        depth = h.builtin_depth_m(lat, lon) - h.DEFAULT_DRAFT_M
        keel_offset = h.DEFAULT_KEEL_M - h.DEFAULT_DRAFT_M  # transducer to keel (m)
        with h.Daemon() as d:
            # No position yet: the parser sees empty depth fields and gives null, never a number.
            blank = parse_live(d, 4)
            kinds = set()
            for r in blank:
                self.assertNotIn("error", r, r)
                kind = r["sentence"][3:6]
                if kind in ("DPT", "DBT", "DBS", "DBK"):
                    kinds.add(kind)
                    v = values(r)
                    for path in ("environment.depth.belowTransducer", "environment.depth.belowSurface",
                                 "environment.depth.belowKeel"):
                        if path in v:
                            self.assertIsNone(v[path], r)
            self.assertEqual(kinds, {"DPT", "DBT", "DBS", "DBK"})

            d.send(h.gga(lat, lon))
            st = d.wait_for(lambda s: s["sounding"]["depth_below_transducer_m"] is not None
                            and abs(s["lat_deg"] - lat) < 1e-6, what="sounding at the position")
            # The daemon's sounding is bottom detection on the echo: within IMO's accuracy of the
            # chart; the parser must read exactly what the daemon sent (one sounding, ship stopped).
            chart = depth
            depth = st["sounding"]["depth_below_transducer_m"]
            self.assertLessEqual(abs(depth - chart), h.imo_tolerance_m(chart), (depth, chart))
            seen = {}
            for r in parse_live(d, 8):
                self.assertNotIn("error", r, r)
                kind = r["sentence"][3:6]
                if kind not in ("DPT", "DBT", "DBS", "DBK"):
                    continue
                self.assertTrue(r["sentence"].startswith("$SD"), r)
                src = r["delta"]["updates"][0]["source"]
                self.assertEqual((src["talker"], src["sentence"]), ("SD", kind))
                seen[kind] = values(r)
            self.assertEqual(set(seen), {"DPT", "DBT", "DBS", "DBK"}, seen)
            dpt, dbt, dbs, dbk = seen["DPT"], seen["DBT"], seen["DBS"], seen["DBK"]
            self.assertAlmostEqual(dpt["environment.depth.belowTransducer"], depth, delta=0.05)
            self.assertAlmostEqual(dpt["environment.depth.transducerToKeel"], keel_offset, delta=0.005)
            self.assertAlmostEqual(dpt["environment.depth.belowKeel"], depth - keel_offset, delta=0.05)
            self.assertNotIn("environment.depth.belowSurface", dpt)  # a negative DPT offset is to the keel
            self.assertAlmostEqual(dbt["environment.depth.belowTransducer"], depth, delta=0.05)
            self.assertAlmostEqual(dbs["environment.depth.belowSurface"], depth + h.DEFAULT_DRAFT_M, delta=0.05)
            self.assertAlmostEqual(dbk["environment.depth.belowKeel"], depth - keel_offset, delta=0.05)
            # The sentences agree with each other to their 0.01 m rounding.
            self.assertAlmostEqual(dbs["environment.depth.belowSurface"] - dbt["environment.depth.belowTransducer"],
                                   h.DEFAULT_DRAFT_M, delta=0.011)
            self.assertAlmostEqual(dbt["environment.depth.belowTransducer"] - dbk["environment.depth.belowKeel"],
                                   keel_offset, delta=0.011)
            self.assertTrue(d.alive())

    def test_the_parser_refuses_a_bad_checksum(self):
        # Guards the test itself: validateChecksum really checks.
        good = h.sentence("SDDBT,40.68,f,12.40,M,6.78,F")
        bad = good[:-4] + ("00" if good[-4:-2] != "00" else "01") + "\r\n"
        good_r, bad_r = parse_stdin([good, bad])
        self.assertEqual(values(good_r)["environment.depth.belowTransducer"], 12.40)
        self.assertIn("invalid", bad_r["error"])


if __name__ == "__main__":
    unittest.main()
