"""The corridor grid is built in the background (issue 18 item 7, docs/charts.md "Corridor grid"):
a daemon on a long route sounds from its first pings, the chart sources answering directly, while
the grid is still being built, and the log says so and how far the build has come.

The scene: a route_depths chart of 10 000 points (100 km, tests/integration/test_chart_startup_bounds.py)
with the default corridor of 500 m each side, and the grid over that route at its default cell
of 5 m: some 7.8 s of CPU to build (docs/performance.md "Charts"). Before, the daemon built it
before it opened a port, so no DPT came for as long; now the first DPT with the route's depth
comes within seconds of start, before the log's "built in" line.

Cheap: the daemon is stopped as soon as the DPT is read; the build stops at its next tile.
"""

import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
from echotwin_harness import Daemon, gga, hdt, imo_tolerance_m  # noqa: E402
from test_chart_startup_bounds import route_points  # noqa: E402

# From the start of the daemon to its first DPT with a depth: the process start and the 10 000-point
# scene read (under a second of CPU), then two pings (a ping at most every second at the default
# range, server/pipeline.cpp; the first bottom is confirmed by the second ping, staggered
# transmissions). Some 3 s; wall time on a shared machine, with the grid's build taking a core
# beside it: a bound with room, still below the 7.8 s of CPU the grid alone took before the daemon
# opened a port.
FIRST_DPT_BOUND_S = 7.0


def dpt_depth(line):
    """The depth of a DPT sentence, or None when its depth field is empty."""
    body = line.strip().split("*")[0]
    f = body.split(",")
    if not f[0].endswith("DPT") or len(f) < 2 or not f[1]:
        return None
    return float(f[1])


def main():
    pts = route_points()
    scene = {"schema": "echotwin.scene/1", "name": "long route, default corridor",
             "charts": [{"kind": "route_depths", "sediment": "silt", "points": pts}],
             "chart_grid": {"mode": "on"},
             "route": {"speed_kn": 8.0, "loop": False, "waypoints": [p[:2] for p in pts]}}
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "long_route.json")
        with open(path, "w") as f:
            json.dump(scene, f)
        lat, lon, depth = pts[5000]
        t0 = time.time()
        with Daemon("--log-level", "info", scene=path) as d:
            up_s = time.time() - t0
            nmea = d.connect_nmea()
            d.send(gga(lat, lon, time.strftime("%H%M%S.00", time.gmtime())) + hdt(90.0))
            got = None
            deadline = t0 + FIRST_DPT_BOUND_S + 10
            while got is None and time.time() < deadline:
                line = nmea.readline()
                assert line, "NMEA output closed"
                got = dpt_depth(line)
                if got is None:
                    d.send(gga(lat, lon, time.strftime("%H%M%S.00", time.gmtime())) + hdt(90.0))
            took = time.time() - t0
            log = d.log.decode(errors="replace")
            assert got is not None, "no DPT with a depth: %s" % log[-2000:]
            assert took < FIRST_DPT_BOUND_S, "first DPT %.1f s after start: %s" % (took, log[-2000:])
            # DPT gives the depth below the transducer; the chart's depth is below chart datum, the
            # surface here (no tide): /api/state's depth below surface is the one to compare.
            below_surface = d.state()["sounding"]["depth_below_surface_m"]
            assert below_surface is not None and abs(below_surface - depth) <= imo_tolerance_m(depth), (below_surface, depth)
            # Sounded while the grid was still being built: the sources answered.
            assert "chart grid: building" in log and "in the background" in log, log[-2000:]
            assert "built in" not in log, "the grid was ready before the first DPT: %s" % log[-2000:]
            print("HTTP up after %.2f s, first DPT %.2f m after %.2f s of start, the grid still building; "
                  "below surface %.2f m (chart %.2f m)" % (up_s, got, took, below_surface, depth))
    print("test_chart_grid_background: ok")


if __name__ == "__main__":
    main()
