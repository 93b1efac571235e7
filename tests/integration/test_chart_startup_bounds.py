"""Start-up is bounded whatever the chart files say (issue 18 item 7), through the real daemon:

- a route_depths chart of 10 000 points (and a route of the same points, so the corridor grid is
  built over it) starts within seconds, and the log says what the grid build did;
- a chart path that is a FIFO is refused at once with a message naming it, instead of blocking
  start-up forever on the open;
- a sparse GeoTIFF of a few kB declaring a grid of 8000 x 8000 cells (244 MiB as float) is refused
  before it is read by the default memory limit of a chart (64 MiB), and the daemon's memory stays low;
- every chart error exits with status 2, as docs/charts.md and docs/operations.md say.
"""

import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
from echotwin_harness import BIN, Daemon, free_port, gga, hdt, imo_tolerance_m  # noqa: E402

# 10 000 points, one every 10 m along a gentle zig-zag eastward from 50.1 N 10.1 W: 100 km of
# route, a dredged channel's depths with a 100 m corridor each side (chart and grid). Before the
# fix every grid node asked every leg (quadratic): 1000 points took 28 s, these never came up.
N_POINTS = 10000
HALF_WIDTH_M = 100
# "Within seconds", in CPU seconds of the daemon until it answers (wall time depends on what else
# the machine runs; the harness gives it 20 s). Measured: 1.3 s (docs/performance.md "Charts").
START_CPU_BOUND_S = 5.0


def route_points():
    lat0, lon0 = 50.1, -10.1
    m_per_deg_lat = 111229.0  # WGS 84 at 50 deg N, near enough for placing test points
    m_per_deg_lon = 71696.0
    pts = []
    for i in range(N_POINTS):
        east = 10.0 * i
        north = 30.0 * math.sin(i / 50.0)
        pts.append([round(lat0 + north / m_per_deg_lat, 7), round(lon0 + east / m_per_deg_lon, 7),
                    round(20.0 + 5.0 * math.sin(i / 300.0), 2)])
    return pts


def cpu_seconds(pid):
    """User + system CPU time of a process so far (s), from /proc/PID/stat (fields 14, 15)."""
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def start_daemon(scene_path, timeout_s):
    """echotwind on free ports; returns (returncode or None, seconds, log text)."""
    args = [os.path.join(BIN, "echotwind"), "--scene", scene_path,
            "--nmea-in", "udp://127.0.0.1:%d" % free_port(), "--nmea-out", "tcp://127.0.0.1:%d" % free_port(),
            "--echogram-out", "tcp://127.0.0.1:%d" % free_port(), "--http", "127.0.0.1:%d" % free_port(),
            "--log-level", "info"]
    t0 = time.time()
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        out, _ = p.communicate(timeout=timeout_s)
        return p.returncode, time.time() - t0, out.decode(errors="replace")
    except subprocess.TimeoutExpired:
        p.kill()
        out, _ = p.communicate()
        return None, time.time() - t0, out.decode(errors="replace")


def test_long_route_starts_quickly(tmp):
    pts = route_points()
    scene = {"schema": "echotwin.scene/1", "name": "10 000 route points",
             "charts": [{"kind": "route_depths", "corridor_half_width_m": HALF_WIDTH_M, "sediment": "silt", "points": pts}],
             "chart_grid": {"mode": "on", "corridor_half_width_m": HALF_WIDTH_M},
             "route": {"speed_kn": 8.0, "loop": False, "waypoints": [p[:2] for p in pts]}}
    path = os.path.join(tmp, "long_route.json")
    with open(path, "w") as f:
        json.dump(scene, f)
    t0 = time.time()
    with Daemon("--log-level", "info", scene=path) as d:
        up_s = time.time() - t0
        cpu_s = cpu_seconds(d.proc.pid)
        assert cpu_s < START_CPU_BOUND_S, "a route of %d points took %.1f s of CPU to start" % (N_POINTS, cpu_s)
        # The grid is built in the background (test_chart_grid_background.py): wait for it here,
        # so that the depth below comes from the finished grid, handed over to the pings.
        deadline = time.time() + 60
        while "built in" not in d.log.decode(errors="replace") and time.time() < deadline:
            time.sleep(0.2)
        log = d.log.decode(errors="replace")
        assert "chart grid: building" in log and "built in" in log, log[-2000:]
        # The chart answers along the route: a fix on the 5000th point sounds the depth there.
        lat, lon, depth = pts[5000]
        deadline = time.time() + 10
        got = None
        while time.time() < deadline:
            d.send(gga(lat, lon) + hdt(90.0))
            got = d.state()["sounding"]["depth_below_surface_m"]
            if got is not None:
                break
            time.sleep(0.2)
        assert got is not None, d.state()["sounding"]
        assert abs(got - depth) <= imo_tolerance_m(depth), (got, depth)
    print("route of %d points: up in %.2f s wall, %.2f s CPU" % (N_POINTS, up_s, cpu_s))


def test_fifo_chart_is_refused(tmp):
    fifo = os.path.join(tmp, "chart.tif")
    os.mkfifo(fifo)
    scene = {"schema": "echotwin.scene/1", "name": "fifo chart",
             "charts": [{"kind": "raster", "path": "chart.tif"}]}
    path = os.path.join(tmp, "fifo.json")
    with open(path, "w") as f:
        json.dump(scene, f)
    rc, took, log = start_daemon(path, 10)
    assert rc is not None, "a FIFO chart path blocked start-up (killed after %.0f s): %s" % (took, log[-500:])
    assert rc == 2, (rc, log)
    assert "FIFO" in log and "chart.tif" in log and "/charts/0" in log, log
    # The CLI refuses it the same way.
    r = subprocess.run([os.path.join(BIN, "echotwin"), "chart", "depth", "--chart", fifo, "--at", "50,-10"],
                       capture_output=True, text=True, timeout=10)
    assert r.returncode == 2 and "FIFO" in r.stderr, (r.returncode, r.stderr)


def make_sparse_tiff(path, n):
    """A GeoTIFF declaring n x n float cells with no data written: a few kB on disk."""
    try:
        from osgeo import gdal, osr
    except ImportError:
        r = subprocess.run(["gdal_create", "-of", "GTiff", "-outsize", str(n), str(n), "-bands", "1", "-ot", "Float32",
                            "-a_srs", "EPSG:4326", "-a_ullr", "-10.2", "50.2", "-10.0", "50.0",
                            "-co", "SPARSE_OK=TRUE", "-co", "TILED=YES", "-co", "COMPRESS=DEFLATE", path],
                           capture_output=True, text=True)
        return r.returncode == 0
    ds = gdal.GetDriverByName("GTiff").Create(path, n, n, 1, gdal.GDT_Float32,
                                              ["SPARSE_OK=TRUE", "TILED=YES", "COMPRESS=DEFLATE"])
    ds.SetGeoTransform([-10.2, 0.2 / n, 0, 50.2, 0, -0.2 / n])
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(4326)
    ds.SetProjection(srs.ExportToWkt())
    ds = None
    return True


def test_huge_declared_raster_is_refused(tmp):
    tif = os.path.join(tmp, "sparse.tif")
    if not make_sparse_tiff(tif, 8000):
        print("SKIP part: neither python3-gdal nor gdal_create to write a sparse GeoTIFF")
        return False
    assert os.path.getsize(tif) < 200_000, os.path.getsize(tif)
    # No max_memory_mb: the default (64 MiB, core/chart/raster_source.hpp) refuses it. Under the
    # former default of 256 MiB this file was read, 244 MiB held for one chart of one ship.
    scene = {"schema": "echotwin.scene/1", "name": "huge raster",
             "charts": [{"kind": "raster", "path": "sparse.tif"}]}
    path = os.path.join(tmp, "huge.json")
    with open(path, "w") as f:
        json.dump(scene, f)
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    rc, took, log = start_daemon(path, 30)
    peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    assert rc == 2, (rc, log[-1000:])
    assert "8000 x 8000" in log and "max_memory_mb" in log and "sparse.tif" in log, log
    # Refused from the header: the daemon never held the grid (8000^2 floats are 244 MiB).
    if peak_kib > before:
        assert peak_kib < 150 * 1024, "peak RSS %d KiB" % peak_kib
    assert took < 10, took
    return True


def main():
    with tempfile.TemporaryDirectory() as tmp:
        test_long_route_starts_quickly(tmp)
        test_fifo_chart_is_refused(tmp)
        test_huge_declared_raster_is_refused(tmp)
    print("ok")


if __name__ == "__main__":
    main()
