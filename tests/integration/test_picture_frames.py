"""Interference rejection and clutter suppression through the daemon's echogram frames (issue 20,
core/sounder/picture.hpp): with another ship's sounder switched on (the instructor's interference
fault, POST /api/faults, on the default L2 scene) the Ping-protocol profile6 frames on the
echogram port carry its lines, and interference_rejection 2 (PUT /api/settings) takes them out;
clutter 2 takes every water sample weaker than its threshold out of the picture. The digital
depth (the bottom detector reads the raw samples) stays the same throughout.

A line is counted where a frame's water column (1 m below the transducer to 1 m above the
detected bottom) holds a sample more than 20 dB above the same range (+-0.5 m) in BOTH
neighbouring frames: an echo of the water or the bottom is in the pings either side, another
sounder's pulse is not (its interval here, 0.07 s, moves it some 22 m from one of our pings to
the next, 0.25 s apart: ping_interval_ms 250 keeps the test short). Two-sided, unlike the device, which can only look back: the count does not use the
device's own rule.
"""

import json
import math
import os
import struct
import sys
import threading
import time
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402

P = h.to_geo(0.0, -3000.0)  # the builtin world's flat floor, about 30 m below the surface
FRAMES = 22                 # 5.5 s of pings at 4 per second
LINE_DB = 20.0              # speckle exceeds both neighbours by 20 dB with probability ~1e-4 per sample pair
WINDOW_M = 0.5


def request(port, method, path, body):
    req = urllib.request.Request("http://127.0.0.1:%d%s" % (port, path), data=json.dumps(body).encode(), method=method,
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


class Feed(threading.Thread):
    def __init__(self, d):
        super().__init__(daemon=True)
        self.d, self.stop = d, False

    def run(self):
        while not self.stop:
            # The fix time with its hundredths: the interferer's phase at each ping follows the
            # input clock, which would step by up to 0.25 s if four fixes a second shared a time.
            now = time.time()
            stamp = time.strftime("%H%M%S", time.gmtime(now)) + ".%02d" % int((now % 1.0) * 100)
            self.d.send(h.gga(P[0], P[1], stamp) + h.hdt(0.0))
            time.sleep(0.25)


def frames(reader, n, after_settings):
    """n pings: (levels in dB, range step m, start m, depth below transducer or None), skipping
    the first two after a settings change (a ping may have been under way)."""
    out, seen = [], 0
    pending = {}
    while len(out) < n:
        msg_id, _, _, payload = reader.next_of({pp.PROFILE6, pp.PING_INFO}, timeout=10)
        if msg_id == pp.PROFILE6:
            p6 = pp.profile6(payload)
            pending[p6["ping_number"]] = p6
            continue
        info = pp.ping_info(payload)
        p6 = pending.pop(info["ping_number"], None)
        if p6 is None:
            continue
        seen += 1
        if seen <= after_settings:
            continue
        lo, hi = p6["min_pwr_db"], p6["max_pwr_db"]
        db = [lo + v / 65535.0 * (hi - lo) for v in p6["pwr_results"]]
        step = p6["length_mm"] / 1000.0 / len(db)
        d = info["depth_below_transducer_m"]
        out.append((db, step, p6["start_mm"] / 1000.0, None if math.isnan(d) else d))
    return out


def water(f):
    db, step, start, depth = f
    end = (depth - 1.0) if depth is not None else start + step * len(db)
    return [k for k in range(len(db)) if 1.0 <= start + step * k <= end]


def count_lines(fs):
    lines = 0
    for n in range(1, len(fs) - 1):
        db, step, _, _ = fs[n]
        w = max(1, int(round(WINDOW_M / step)))
        a, b = fs[n - 1][0], fs[n + 1][0]

        def ref(x, k):
            return max(x[max(0, k - w):k + w + 1])

        if any(db[k] > max(ref(a, k), ref(b, k)) + LINE_DB for k in water(fs[n])):
            lines += 1
    return lines


def weak_fraction(fs, lo_db, hi_db):
    """The share of water samples drawn between lo_db and hi_db (the noise floor's colours)."""
    total = weak = 0
    for f in fs:
        for k in water(f):
            total += 1
            weak += lo_db <= f[0][k] < hi_db
    return weak / max(total, 1)


def main():
    with h.Daemon() as d:
        feed = Feed(d)
        feed.start()
        try:
            d.wait_for(lambda s: (s.get("sounding") or {}).get("depth_below_transducer_m") is not None, 15, "a depth")
            st, body = request(d.http_port, "PUT", "/api/settings",
                               {"range_m": 50, "shift_m": 0, "auto_range": False, "ping_interval_ms": 250,
                                "interference_rejection": 0, "clutter": 0})
            assert st == 200, body
            st, body = request(d.http_port, "POST", "/api/faults",
                               {"fault": "interference", "args": {"on": True, "interval_s": 0.07, "jitter_s": 0.002}})
            assert st == 200, body
            reader = pp.Reader(d.connect_echogram())
            before = frames(reader, FRAMES, 2)
            if not before[0][0]:
                print("test_picture_frames: the daemon sends pings without samples (no echo engine): skipped")
                sys.exit(77)
            n0 = count_lines(before)
            st, body = request(d.http_port, "PUT", "/api/settings", {"interference_rejection": 2})
            assert st == 200 and body.get("interference_rejection") == 2, body
            after = frames(reader, FRAMES, 2)
            n2 = count_lines(after)
            print("interference lines in %d frames: IR off %d, IR 2 %d" % (FRAMES - 2, n0, n2))
            # One pulse per 0.07 s lands in the 1 .. ~27 m water column (35 ms of the 67 ms receive
            # window) in at most half the pings (the schedule's phase against the interferer's, and
            # pings skipped while the engine is busy, make it 5 to 13 of 20 in trials); fewer than 3
            # means the source is off.
            assert n0 >= 3, "the interference source drew only %d lines" % n0
            assert n2 == 0, "IR 2 left %d interference lines" % n2
            # The digital depth is the raw samples' either way: the same flat floor. (A pulse that
            # lands on the bottom's range misleads detection in a ping now and then, with or
            # without IR: the median, not the mean.)
            d0 = sorted(f[3] for f in before if f[3] is not None)
            d2 = sorted(f[3] for f in after if f[3] is not None)
            # The bottom was acquired before the interferer came on, so every frame is a tracking
            # ping. The detector rejects a pulse unless the previous ping had one within 0.4 m of the
            # same range: at 0.07 s between pulses (52.5 m apart) about (0.75 + 0.8) / 52.5 = 3 % of
            # them survive, and only one inside the tracking gate ahead of the floor (2.6 of the 52.5
            # m) costs the ping: 0.2 % (docs/model.md, "Another sounder's pulses";
            # tests/physics/test_detection_blanking.py). Bound, as there: all but 5 % of the frames.
            need = int(0.95 * len(before))
            print("frames with a depth: IR off %d, IR 2 %d of %d" % (len(d0), len(d2), len(before)))
            assert len(d0) >= need and len(d2) >= need, (len(d0), len(d2), need)
            # The flat floor's leading edge jitters by a sample or two (0.05 m each): 0.15 m.
            assert abs(d0[len(d0) // 2] - d2[len(d2) // 2]) < 0.15, (d0, d2)

            # Clutter suppression: the weakest colours (-70 dB, the palette's floor, up to level 2's
            # -58 dB threshold) are emptied; the bottom stays.
            weak0 = weak_fraction(after, -70.0, -58.01)
            st, body = request(d.http_port, "PUT", "/api/settings", {"clutter": 2, "interference_rejection": 0})
            assert st == 200 and body.get("clutter") == 2, body
            cl = frames(reader, 8, 2)
            weak2 = weak_fraction(cl, -70.0, -58.01)
            shown0 = weak_fraction(after, -70.0, 100.0)
            shown2 = weak_fraction(cl, -70.0, 100.0)
            print("water samples drawn: clutter off %.3f (%.3f in the weakest 12 dB), clutter 2 %.3f (%.3f)"
                  % (shown0, weak0, shown2, weak2))
            assert weak0 > 0.01, "no noise floor to suppress (%.4f)" % weak0
            assert weak2 == 0.0, "clutter 2 left %.4f of the water in its weakest colours" % weak2
            # (The share of all water samples drawn is not compared: rejection is off again in these
            # frames, so the interferer's lines are back in them and can outweigh what was emptied.)
            # The bottom's echo (tens of dB above the threshold) is drawn in every frame: the
            # strongest sample within 1 m below the floor's top stays above -58 dB.
            floor = d0[len(d0) // 2]
            for db, step, start, _ in cl:
                echo = max(db[k] for k in range(len(db)) if floor <= start + step * k <= floor + 1.0)
                assert echo > -58.0, "the bottom went with the clutter (%.1f dB)" % echo
            st, body = request(d.http_port, "PUT", "/api/settings", {"clutter": 4})
            assert st == 400 and body["error"] == "/clutter: 4 is not 0 (off), 1, 2 or 3", body
        finally:
            feed.stop = True
        assert d.alive(), "echotwind died"
    print("test_picture_frames: ok")


if __name__ == "__main__":
    main()
