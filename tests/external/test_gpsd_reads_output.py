"""Issue 7: gpsd's own NMEA decoder (`gpsdecode` from Debian's gpsd-clients 3.22) reads the daemon's
live TCP NMEA output and reports the depth under the position it was fed.

How the fix gets into gpsd's stream: gpsd 3.22 decodes only DBT of our sentence set and reports
depth only as part of a TPV report, which needs a position fix (RMC/GGA) in the same stream. The
daemon outputs what an echo sounder outputs (DESIGN §5.3: DPT, DBT, DBS, DBK, ALR; no position
pass-through, as a real FE-800 has none), so the test itself does what a ship's NMEA multiplexer
does: it writes the RMC and GGA it sends to the daemon's UDP input, and every line the daemon
sends on its TCP port, into gpsdecode's standard input in the order they happen (both from this
one thread, so the interleaving is time order). The depth in gpsd's TPV reports comes only from the
daemon's DBT lines; the test checks it against the documented synthetic world at two positions of
different depth; that with no DBT in the stream gpsd reports no depth at all; and that when the
daemon's own input stops (gpsd still getting the fix) its blank DBT fields give gpsd no depth, not
the last one.
"""

import json
import os
import select
import shutil
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "integration"))
import echotwin_harness as h  # noqa: E402

GPSDECODE = shutil.which("gpsdecode") or "/usr/bin/gpsdecode"


def rmc_gga_now(lat, lon):
    """RMC (with the date) and GGA at the wall clock's time, so the input clock keeps up."""
    now = time.time()
    tod = time.strftime("%H%M%S", time.gmtime(now)) + ".%02d" % int((now % 1) * 100)
    date = time.strftime("%d%m%y", time.gmtime(now))
    rmc = h.sentence("GPRMC,%s,A,%s,%s,0.0,0.0,%s,,,A" % (tod, h.dm(lat, 2, "N", "S"), h.dm(lon, 3, "E", "W"), date))
    return rmc + h.gga(lat, lon, tod)


class Multiplexer:
    """The daemon's TCP NMEA output and the fed fix, merged in time order into gpsdecode."""

    def __init__(self, d):
        self.d = d
        self.sock = h.socket.create_connection(("127.0.0.1", d.tcp_port), timeout=5)
        self.buf = b""
        self.synced = False

    def close(self):
        self.sock.close()

    def drain(self):
        """Throws away what the daemon sent before now, including a partial line."""
        self.sock.setblocking(False)
        try:
            while True:
                if not self.sock.recv(65536):
                    raise AssertionError("daemon closed the NMEA connection")
        except BlockingIOError:
            pass
        finally:
            self.sock.setblocking(True)
        self.buf = b""
        self.synced = False

    def run(self, lat, lon, seconds, feed_daemon=True):
        """Writes the fix to gpsdecode (and, with feed_daemon, sends it to the daemon) for `seconds`;
        returns gpsdecode's JSON reports and the daemon's lines."""
        dec = subprocess.Popen([GPSDECODE, "-j"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE)
        daemon_lines = []
        self.stream = b""  # everything written to gpsdecode, in order
        end = time.time() + seconds
        next_fix = 0.0
        try:
            while time.time() < end:
                if time.time() >= next_fix:
                    fix = rmc_gga_now(lat, lon)
                    if feed_daemon:
                        self.d.send(fix)
                    dec.stdin.write(fix.encode())
                    self.stream += fix.encode()
                    next_fix = time.time() + 0.5
                r, _, _ = select.select([self.sock], [], [], max(0.0, min(next_fix, end) - time.time()))
                if r:
                    data = self.sock.recv(65536)
                    if not data:
                        raise AssertionError("daemon closed the NMEA connection")
                    self.buf += data
                    *lines, self.buf = self.buf.split(b"\r\n")
                    if not self.synced and lines:
                        lines = lines[1:]  # the first piece may be the tail of a line sent before drain()
                        self.synced = True
                    for line in lines:
                        daemon_lines.append(line.decode("ascii"))
                        dec.stdin.write(line + b"\r\n")
                        self.stream += line + b"\r\n"
                dec.stdin.flush()
            out, err = dec.communicate(timeout=30)
        finally:
            if dec.poll() is None:
                dec.kill()
                dec.wait()
        self.assertion(dec.returncode == 0, "gpsdecode failed: %s" % err.decode(errors="replace"))
        reports = [json.loads(l) for l in out.decode().splitlines() if l.strip()]
        return reports, daemon_lines

    @staticmethod
    def assertion(ok, why):
        if not ok:
            raise AssertionError(why)


class Gpsd(unittest.TestCase):
    def setUp(self):
        if not os.path.exists(GPSDECODE):
            self.fail("gpsdecode is not installed (Debian gpsd-clients, scripts/setup)")

    def test_gpsdecode_reports_the_depth_at_each_fed_position(self):
        # Two positions 23 m apart in depth on flat parts of the synthetic world (docs/scene.md).
        places = [h.to_geo(2000, -2500), h.to_geo(-1200, 0)]
        expected = [h.builtin_depth_m(lat, lon) - h.DEFAULT_DRAFT_M for lat, lon in places]
        self.assertGreater(abs(expected[0] - expected[1]), 10)
        with h.Daemon() as d:
            mux = Multiplexer(d)
            try:
                for (lat, lon), want in zip(places, expected):
                    deadline = time.time() + 15
                    while True:
                        d.send(rmc_gga_now(lat, lon))
                        s = d.state()
                        snd = s["sounding"]
                        if (s["lat_deg"] is not None and abs(s["lat_deg"] - lat) < 1e-6
                                and snd["depth_below_transducer_m"] is not None
                                and abs(snd["depth_below_transducer_m"] - want) < 1.0):
                            break
                        self.assertLess(time.time(), deadline, "no sounding at %s: %s" % ((lat, lon), s))
                        time.sleep(0.2)
                    # From here on every DBT the daemon sends is a sounding at this position.
                    mux.drain()
                    reports, lines = mux.run(lat, lon, 4.0)
                    dbt = [l for l in lines if l.startswith("$SDDBT,")]
                    self.assertGreaterEqual(len(dbt), 2, lines)
                    tpv = [r for r in reports if r.get("class") == "TPV"]
                    with_depth = [r for r in tpv if "depth" in r]
                    self.assertGreaterEqual(len(with_depth), 2, reports)
                    for r in with_depth:
                        self.assertGreaterEqual(r["mode"], 2, r)
                        self.assertAlmostEqual(r["lat"], lat, delta=1e-6)
                        self.assertAlmostEqual(r["lon"], lon, delta=1e-6)
                        # The daemon's depth is detection on the echo: IMO accuracy against the chart.
                        self.assertAlmostEqual(r["depth"], want, delta=h.imo_tolerance_m(want), msg=r)
                    # gpsd took each report's depth from a DBT the daemon sent (metres field).
                    sent_m = {round(float(l.split(",")[3]), 2) for l in dbt if l.split(",")[3]}
                    for r in with_depth:
                        self.assertIn(round(r["depth"], 2), sent_m, (r, dbt))

                depth_stream = mux.stream  # the last position's run, DBT lines with depth included

                # The daemon's input stops; gpsd still gets the fix. Once the daemon has raised its
                # input alarm (scene input_timeout_s 5) its DBT fields are empty: gpsd has no depth.
                deadline = time.time() + 20
                while d.metrics()['echotwin_alarm_active{alarm="input_lost"}'] != 1:
                    self.assertLess(time.time(), deadline, "no input alarm")
                    time.sleep(0.2)
                mux.drain()
                reports, lines = mux.run(lat, lon, 3.0, feed_daemon=False)
                self.assertTrue(any(l.startswith("$SDDBT,,f,,M,,F*") for l in lines), lines)
                tpv = [r for r in reports if r.get("class") == "TPV"]
                self.assertTrue(tpv and all("depth" not in r and r["mode"] >= 2 for r in tpv), tpv)

                # The same stream without the daemon's DBT lines: gpsd still has its fixes but no
                # depth, so the depth above came from the daemon, not from anything the test wrote.
                without = b"".join(l + b"\n" for l in depth_stream.split(b"\n") if l and not l.startswith(b"$SDDBT"))
                dec = subprocess.run([GPSDECODE, "-j"], input=without, capture_output=True, timeout=30, check=True)
                tpv = [json.loads(l) for l in dec.stdout.decode().splitlines() if l.strip()]
                self.assertTrue(tpv and all("depth" not in r and r["mode"] >= 2 for r in tpv), tpv)
            finally:
                mux.close()
            self.assertTrue(d.alive())


if __name__ == "__main__":
    unittest.main()
