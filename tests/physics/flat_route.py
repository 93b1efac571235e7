"""Shared by the transducer-placement tests (test_squat.py, test_lever_arm.py): a flat seabed along
a straight route (a route_depths chart of one depth between two points, the route on that line),
rendered by `echotwin render` or run by a live echotwind fed GGA and attitude, and the sentences
both feed it (PASHR's time field, hhmmss with milliseconds).
"""

import json
import os
import sys
import time

HERE = os.path.dirname(__file__)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "integration"))
import seabed_integral as si  # noqa: E402
import echotwin_harness as h  # noqa: E402


def scene(a, b, depth_m, draft_m, frequency_hz, speed_kn, fidelity="L1", range_m=50, device=None, transducer=None,
          ship=None):
    """The flat route: depth_m below chart datum from a to b (medium sand), the route a -> b at
    speed_kn without looping, device and water sound speed 1500 m/s. device, transducer and ship
    add their keys to those sections (a ship section only when given)."""
    s = {"schema": "echotwin.scene/1", "fidelity": fidelity,
         "transducer": dict({"draft_m": draft_m, "frequencies_hz": [frequency_hz]}, **(transducer or {})),
         "charts": [{"kind": "route_depths", "points": [list(a) + [depth_m], list(b) + [depth_m]],
                     "sediment": "medium-sand"}],
         "device": dict({"range_m": range_m, "sound_speed_mps": 1500}, **(device or {})),
         "water": {"sound_speed_mps": 1500},
         "route": {"speed_kn": speed_kn, "loop": False, "waypoints": [list(a), list(b)]}}
    if ship is not None:
        s["ship"] = dict(ship)
    return s


def hhmmss(t):
    t = t % 86400
    return "%02d%02d%06.3f" % (int(t // 3600), int(t % 3600 // 60), t % 60)


def pashr(t, heading, roll, pitch, heave=0.0):
    """PASHR (roll + starboard down, pitch + bow up, heave + up) at time t."""
    return h.sentence("PASHR,%s,%.2f,T,%+.2f,%+.2f,%+.2f,0.010,0.010,0.010,1,1" % (hhmmss(t), heading, roll, pitch, heave))


def rendered_rows(test, scene_dict, tmp, pings=6, extra=()):
    """`echotwin render` of the scene at L1: the CSV rows from the third ping on (the first ping
    gives no depth and the second confirms it under staggered transmissions), each with a
    detected depth."""
    rows, _ = si.render(scene_dict, pings, "L1", tmp=tmp, extra=extra)
    test.assertGreaterEqual(len(rows), pings)
    for r in rows[2:]:
        test.assertTrue(r["detected_depth_below_transducer_m"], r)
    return rows[2:]


def daemon_dpts(test, scene_dict, path, datagram, ready, what, n=3):
    """A live echotwind on the scene (written to path) fed `datagram(t)` every 0.2 s; once its
    /api/state satisfies ready(state), the depths of the next n DPT sentences that carry one.
    Returns (that state, the depths)."""
    with open(path, "w") as f:
        json.dump(scene_dict, f)
    with h.Daemon(scene=path) as d, h.Feed(d, round_fn=lambda t: [datagram(t)], period_s=0.2):
        state = d.wait_for(ready, what=what)
        nmea = d.connect_nmea()  # from now on: no sentence from before the state was ready
        seen = []
        deadline = time.time() + 10
        while len(seen) < n and time.time() < deadline:
            line = h.read_until(nmea, lambda x: x[3:6] == "DPT", timeout=5)
            if line.split(",")[1]:
                seen.append(float(line.split(",")[1]))
        test.assertGreaterEqual(len(seen), n, what)
        return state, seen
