"""Detection with the transmission (zero) line on and another ship's sounder near, through
`echotwin render` (core/detection/bottom_detector.hpp; docs/model.md "Bottom detection": "Blanking"
and "Another sounder's pulses").

- Blanking: the detector blanks the pulse (c tau / 2) and the transducer's ring-down after it, as
  far as the ring-down falls (to the noise, or to where an echo rises out of it), not a fixed
  range: the default scene's route (3.5 to 40 m under the transducer) gives the right depth with
  the line on, and a 0.5-2 m bottom on the shortest pulse (0.1 ms, the 10 m scale) is found at both
  frequencies. A bottom inside the ring-down (0.3 m at 50 kHz: the ring-down falls 121 dB/m from
  the ceiling at 0.24 m, so an echo there rises only a few dB out of it) gives no depth, never its
  surface multiple at 2 R + draft.
- Interference: another sounder's pulses (one way, 1 ms long, at a range that moves from ping to
  ping) are rejected by comparing each sample with the previous ping: over a flat 17.5 m bottom well
  above the noise the depth is right in every ping it is given and given in nearly every ping.
"""

import csv
import json
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import echo_render as er  # noqa: E402

DRAFT_M = 2.5
C = 1500.0
CEILING_DB = 20.0  # phenomena.receiver.ceiling_db default


def imo_tolerance_m(depth_m):
    # IMO MSC.74(69) Annex 4: +-0.5 m on the 20 m scale, +-5 m on the 200 m scale, or 2.5 % of the
    # depth, whichever is greater; the scenes here use scales up to 50 m: max(0.5 m, 2.5 %).
    return max(0.5, 0.025 * depth_m)


def render(tmp, tag, scene, pings, samples=False, scene_path=None, seed=1, fidelity="L2"):
    if scene_path is None:
        scene_path = os.path.join(tmp, tag + ".json")
        with open(scene_path, "w") as f:
            json.dump(scene, f)
    out = os.path.join(tmp, tag + ".csv")
    cmd = [er.EXE, "render", "--scene", scene_path, "--pings", str(pings), "--fidelity", fidelity,
           "--png", os.path.join(tmp, tag + ".png"), "--csv", out, "--seed", str(seed)]
    if samples:
        cmd += ["--samples", os.path.join(tmp, tag + ".samples")]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise AssertionError("echotwin render failed (%d): %s" % (r.returncode, r.stderr))
    with open(out) as f:
        rows = [(float(x["true_depth_below_transducer_m"]) if x["true_depth_below_transducer_m"] else None,
                 float(x["detected_depth_below_transducer_m"]) if x["detected_depth_below_transducer_m"] else None)
                for x in csv.DictReader(f)]
    first = None
    if samples:
        with open(os.path.join(tmp, tag + ".samples")) as f:
            v = f.readline().rstrip("\n").split(",")
            first = (float(v[1]), float(v[2]), [float(x) for x in v[3:]])
    return rows, first


def flat(depth_below_transducer_m, frequency_hz, range_m, interference=None):
    ph = {"speckle": {}, "transmission_line": {}}
    if interference:
        ph["interference"] = interference
    return er.flat_scene(depth_below_transducer_m + DRAFT_M, "medium-sand", fidelity="L2", phenomena=ph,
                         frequency_hz=frequency_hz, range_m=range_m, draft_m=DRAFT_M,
                         beam_width_deg=30.0 if frequency_hz < 1e5 else 10.0)


class Blanking(unittest.TestCase):
    def setUp(self):
        er.require_binary()
        self.tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self.tmp.cleanup)

    def test_default_scene_route_with_the_zero_line(self):
        # The shipped default scene (the demo's, transmission line on): its whole 10 km loop at
        # 10 kn, 2500 s at 2 pings/s, from 3.5 to 40 m under the transducer. The zero line is drawn
        # (the first samples, inside the 0.3 ms pulse of the 50 m scale, sit at the receiver's
        # ceiling) and no ping's depth is the ring-down or otherwise wrong.
        path = os.path.join(er.SCENES, "default.json")
        with open(path) as f:
            self.assertIn("transmission_line", json.load(f)["phenomena"], "the default scene has no zero line")
        rows, (start, step, first) = render(self.tmp.name, "default", None, 5000, samples=True, scene_path=path)
        pulse_m = C * 0.3e-3 / 2.0
        inside = [db for k, db in enumerate(first) if start + (k + 1) * step <= pulse_m]
        self.assertTrue(inside and min(inside) >= CEILING_DB - 0.5, "no zero line drawn: %s" % first[:6])
        truths = [t for t, _ in rows if t is not None]
        self.assertLess(min(truths), 5.0, "the route no longer reaches shallow water")
        wrong = [(i, t, d) for i, (t, d) in enumerate(rows) if d is not None and (t is None or abs(d - t) > imo_tolerance_m(t))]
        self.assertEqual(wrong, [], "wrong depths (ping, truth, detected): %s" % wrong[:10])
        given = sum(1 for t, d in rows if t is not None and d is not None)
        # Nearly every ping: the pings lost are the first (a fresh acquisition waits for the second)
        # and those under dense aeration at speed (the bubble drop-outs, docs/model.md "Bubbles"),
        # each with the ping after it (the interference rejection's reference is the ping before).
        # Measured: 4936 of 5000. 97 %: our bound, twice the share lost.
        self.assertGreaterEqual(given, 0.97 * len(truths), "depth in only %d of %d pings" % (given, len(truths)))
        shallow = [d for t, d in rows if t is not None and t < 5.0]
        self.assertGreaterEqual(sum(d is not None for d in shallow), 0.97 * len(shallow), "shallow water lost")

    def test_shallow_bottoms_on_the_shortest_pulse(self):
        # 0.1 ms on the 10 m scale: the ring-down falls from the ceiling at 0.24 m (50 kHz, 121 dB/m)
        # and 0.09 m (200 kHz, 485 dB/m); a bottom at 0.5 m rises over 15 dB out of it at both. Every
        # ping after the first gives the depth within IMO's 0.5 m (20 m scale).
        for f_hz in (50000, 200000):
            for depth in (0.5, 1.0, 2.0):
                rows, _ = render(self.tmp.name, "s%d_%g" % (f_hz, depth), flat(depth, f_hz, 10), 6)
                got = [(t, d) for t, d in rows[1:] if d is not None]
                self.assertEqual(len(got), len(rows) - 1, "%d Hz, %.1f m: depths %s" % (f_hz, depth, rows))
                for t, d in got:
                    self.assertLessEqual(abs(d - t), 0.5, "%d Hz, %.1f m: %.2f m" % (f_hz, depth, d))

    def test_a_bottom_inside_the_ring_down_gives_no_depth_not_its_multiple(self):
        # 0.3 m at 50 kHz: the echo rises a few dB out of the ring-down (under min_snr_db), so it
        # cannot be found; its surface multiple at 2 x 0.3 + 2.5 = 3.1 m is a clear echo, and must
        # not be reported. 1 m on the 200 m scale (1 ms, pulse to 0.75 m): a depth within IMO's
        # accuracy or none.
        rows, _ = render(self.tmp.name, "hidden", flat(0.3, 50000, 10), 6)
        self.assertEqual([d for _, d in rows if d is not None], [], "a bottom hidden in the ring-down gave %s" % rows)
        rows, _ = render(self.tmp.name, "long", flat(1.0, 50000, 200), 6)
        for t, d in rows:
            if d is not None:
                self.assertLessEqual(abs(d - t), 0.5, "1 m under a 1 ms pulse: %.2f m" % d)


    def test_a_noise_free_floor_is_not_a_ring_down(self):
        # L0 (the seed's image method) draws no noise: a flat -120 dB floor from the pulse's end to
        # the bottom. The blanking walks the ring-down while it falls; a flat run is not a fall, so
        # the blanking ends at the pulse and the rock bottom 30 m down is found in every ping after
        # the first (the first waits for a second ping's confirmation). With flat runs walked, the
        # blanking reached the bottom's edge and the depth came in about half the pings.
        path = os.path.join(er.SCENES, "seed_fig11_rock.json")
        pings = 20
        rows, _ = render(self.tmp.name, "l0", None, pings, scene_path=path, fidelity="L0")
        wrong = [(i, t, d) for i, (t, d) in enumerate(rows) if d is not None and abs(d - t) > imo_tolerance_m(t)]
        self.assertEqual(wrong, [])
        given = sum(d is not None for _, d in rows)
        self.assertGreaterEqual(given, pings - 1, "L0: a depth in %d of %d pings" % (given, pings))


class Interference(unittest.TestCase):
    def setUp(self):
        er.require_binary()
        self.tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self.tmp.cleanup)

    def check(self, tag, interference, pings, need, from_ping=0):
        rows, _ = render(self.tmp.name, tag, flat(17.5, 50000, 50, interference), pings)
        wrong = [(i, t, d) for i, (t, d) in enumerate(rows)
                 if i >= from_ping and d is not None and abs(d - t) > imo_tolerance_m(t)]
        self.assertEqual(wrong, [], "%s: wrong depths (ping, truth, detected): %s" % (tag, wrong))
        given = sum(d is not None for _, d in rows)
        self.assertGreaterEqual(given, need, "%s: depth in %d of %d pings" % (tag, given, pings))
        return given

    def test_another_sounders_pulses_give_no_wrong_depth(self):
        # The flat 17.5 m bottom lies some 60 dB over the noise on the 50 m scale: every ping has
        # it. A pulse (0.75 m long) is rejected unless the previous ping had one within 0.4 m of
        # the same range; at 0.07 s between pulses (52.5 m apart, one or none in the window) that
        # happens in about (0.75 + 0.8) / 52.5 = 3 % of the pulses, and only a pulse within the
        # tracking gate ahead of the bottom, 2.6 of the 52.5 m, then costs the ping: 0.2 %. At 40 dB
        # every 23 ms (17 m apart, two or three per ping) 9 % of the pulses survive, 0.5 % land in
        # the gate ahead: nearly every ping either way. The first ping waits for a second one.
        # Bound: all but the first and 5 % of the rest.
        pings = 60
        need = int(0.95 * (pings - 1))
        self.check("ir70ms", {"interval_s": 0.07, "jitter_s": 0.002, "level_db": 6.0}, pings, need)
        # Known limit (docs/model.md): the first acquisition has one ping as its reference, so under
        # dense strong pulses a pulse that landed where the first ping had one can be taken at the
        # very first depth; a wrong track is left at once (its next ping does not confirm it).
        self.check("ir23ms", {"interval_s": 0.023, "jitter_s": 0.002, "level_db": 40.0}, pings, need, from_ping=2)


if __name__ == "__main__":
    unittest.main()
