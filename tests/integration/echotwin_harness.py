"""Shared harness for the integration and external-client tests: starts the real echotwind on
127.0.0.1 ports of its own, sends datagrams, reads the TCP NMEA output and the HTTP API.

Everything is bounded in time; the daemon is stopped (SIGTERM, then SIGKILL) when the test ends.
"""

import functools
import json
import math
import os
import signal
import socket
import struct
import subprocess
import threading
import time
import urllib.request

BIN = os.environ.get("ECHOTWIN_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "build", "release", "bin"))
TESTS = os.environ.get("ECHOTWIN_TESTS", os.path.join(os.path.dirname(__file__), ".."))


def free_port(kind=socket.SOCK_STREAM):
    """A port the kernel just handed out; both TCP and UDP are checked free."""
    while True:
        with socket.socket(socket.AF_INET, kind) as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        other = socket.SOCK_DGRAM if kind == socket.SOCK_STREAM else socket.SOCK_STREAM
        try:
            with socket.socket(socket.AF_INET, other) as s:
                s.bind(("127.0.0.1", port))
            return port
        except OSError:
            continue


def nmea_checksum(body):
    return functools.reduce(lambda a, c: a ^ ord(c), body, 0)


def sentence(body):
    return "$%s*%02X\r\n" % (body, nmea_checksum(body))


def checksum_ok(line):
    line = line.strip()
    if not line.startswith("$") or "*" not in line:
        return False
    body, cs = line[1:].rsplit("*", 1)
    return len(cs) == 2 and int(cs, 16) == nmea_checksum(body)


def dm(value, deg_digits, pos, neg):
    a = abs(value)
    d = int(a)
    m = (a - d) * 60.0
    return "%0*d%08.5f,%s" % (deg_digits, d, m, pos if value >= 0 else neg)


def gga(lat, lon, t="120000.00"):
    return sentence("GPGGA,%s,%s,%s,1,10,0.9,0.0,M,50.0,M,," % (t, dm(lat, 2, "N", "S"), dm(lon, 3, "E", "W")))


def hdt(heading):
    return sentence("HEHDT,%.1f,T" % heading)


# The embedded synthetic world (docs/scene.md), re-derived here from its documented formula so the
# test does not trust the C++ it checks. Local east/north use the WGS 84 radii of curvature at the
# origin; over a few km this agrees with the C++ tangent plane to well under a centimetre.
ORIGIN = (50.10, -10.10)


def to_local(lat, lon):
    a = 6378137.0
    f = 1 / 298.257223563
    e2 = f * (2 - f)
    phi0 = math.radians(ORIGIN[0])
    n = a / math.sqrt(1 - e2 * math.sin(phi0) ** 2)
    m = a * (1 - e2) / (1 - e2 * math.sin(phi0) ** 2) ** 1.5
    return (math.radians(lon - ORIGIN[1]) * n * math.cos(phi0), math.radians(lat - ORIGIN[0]) * m)


def to_geo(east, north):
    a = 6378137.0
    f = 1 / 298.257223563
    e2 = f * (2 - f)
    phi0 = math.radians(ORIGIN[0])
    n = a / math.sqrt(1 - e2 * math.sin(phi0) ** 2)
    m = a * (1 - e2) / (1 - e2 * math.sin(phi0) ** 2) ** 1.5
    return (ORIGIN[0] + math.degrees(north / m), ORIGIN[1] + math.degrees(east / (n * math.cos(phi0))))


def builtin_depth_m(lat, lon):
    e, n = to_local(lat, lon)
    regional = 30.0 + 15.0 * math.tanh(e / 1500.0)
    off = abs(e - (-600.0))
    if off <= 100.0:
        w = 1.0
    elif off < 160.0:
        w = 0.5 * (1 + math.cos(math.pi * (off - 100.0) / 60.0))
    else:
        w = 0.0
    natural = max(regional, w * 28.0 + (1 - w) * regional)
    g = math.exp(-((e - 800.0) ** 2 + (n - 600.0) ** 2) / (2 * 150.0 ** 2))
    return natural - g * (natural - 6.0)


DEFAULT_DRAFT_M = 2.5
DEFAULT_KEEL_M = 3.2
DEFAULT_RANGE_M = 50.0  # scenes/default.json device.range_m


def imo_tolerance_m(depth_m, range_m=DEFAULT_RANGE_M):
    """IMO MSC.74(69) Annex 4 accuracy of a navigational echo sounder: +-0.5 m on the 20 m scale,
    +-2.5 % of the depth otherwise (acoustics.md §1.16).

    The daemon's depth is bottom detection's leading edge on the echo engine's ping, not the chart's
    number: it is measured with the device's 1500 m/s while the default water (10 degC, 35 PSU)
    carries sound at about 1490 m/s (Mackenzie 1981), so it reads about 0.7 % deeper than the chart
    minus the draft, and on a slope it reads the closest point in the beam, as a real sounder does.
    The tests hold it to the accuracy a sounder must meet against that chart truth."""
    return 0.5 if range_m <= 20.0 else 0.025 * depth_m


# The default scene's ping interval: the 50 m range's two-way travel time (67 ms) plus processing is
# under the device's fastest repetition, max_ping_rate_hz 2 (server/pipeline.hpp ping_interval_s).
PING_INTERVAL_S = 0.5


def pings_wait_s(pings, interval_s=PING_INTERVAL_S):
    """How long `pings` more pings may take: each is due one interval after the last, and on a
    loaded machine a ping that finds its predecessor still running is skipped (counted in
    echotwin_pings_skipped_busy_total), so up to every other one; plus 5 s for a starved timer or
    a daemon still coming up. A bound to fail at, not a wait: the waits end on their condition."""
    return 2.0 * pings * interval_s + 5.0


class Daemon:
    """echotwind on free 127.0.0.1 ports. Use as a context manager.

    It runs with --no-degrade unless degrade=True: on a loaded machine (a CI runner with tests in
    parallel) the engine threads, at nice +10, miss ping deadlines, and the degradation policy
    would then take the echo down to the depth only within seconds (docs/performance.md "Deadlines
    under load"), so a test of anything else would see another picture than its scene's. The
    policy's own tests ask for it."""

    def __init__(self, *extra_args, scene=None, degrade=False):
        self._extra_args, self._scene, self._degrade = extra_args, scene, degrade
        self._choose_ports()
        self.proc = None
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.clients = []

    def _choose_ports(self):
        self.udp_port = free_port(socket.SOCK_DGRAM)
        self.tcp_port = free_port()
        self.http_port = free_port()
        self.echo_port = free_port()  # echogram (Ping protocol), issue 7
        self.args = [os.path.join(BIN, "echotwind"),
                     "--nmea-in", "udp://127.0.0.1:%d" % self.udp_port,
                     "--nmea-out", "tcp://127.0.0.1:%d" % self.tcp_port,
                     "--echogram-out", "tcp://127.0.0.1:%d" % self.echo_port,
                     "--http", "127.0.0.1:%d" % self.http_port] + \
            ([] if "--log-level" in self._extra_args else ["--log-level", "warn"]) + \
            ([] if self._degrade else ["--no-degrade"]) + list(self._extra_args)
        if self._scene:
            self.args += ["--scene", self._scene]
        self._chosen = (list(self.args), self.udp_port, self.tcp_port, self.http_port, self.echo_port)

    def __enter__(self):
        # A port free_port() handed out can be taken before the daemon binds it (a client socket of
        # a test running in parallel gets it as its ephemeral port): then the daemon exits at once
        # saying so, and it is started again on other ports, unless the test has changed the
        # command line or read the ports already (it would then talk to the old ones).
        for attempt in range(5):
            try:
                return self._start()
            except RuntimeError as e:
                untouched = self._chosen == (self.args, self.udp_port, self.tcp_port, self.http_port, self.echo_port)
                taken = "Address already in use" in str(e) and untouched
                if not taken or attempt == 4:
                    raise
                self._choose_ports()

    def _start(self):
        self.proc = subprocess.Popen(self.args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        # The daemon's log is read as it comes (a full pipe would stop the daemon at its next log
        # line); the newest 64 KiB are kept for the error messages.
        self.log = bytearray()
        self.log_reader = threading.Thread(target=self._read_log, daemon=True)
        self.log_reader.start()
        deadline = time.time() + 20
        while time.time() < deadline:
            if self.proc.poll() is not None:
                self.log_reader.join(2)
                raise RuntimeError("echotwind exited early: %s" % self.log.decode(errors="replace"))
            try:
                self.state()
                return self
            except OSError:
                time.sleep(0.05)
        # Not up in time: stop it, or it outlives the test (a start-up that hangs keeps its CPU).
        self.proc.kill()
        self.proc.wait()
        raise RuntimeError("echotwind did not come up within 20 s")

    def __exit__(self, *exc):
        self.udp.close()
        for c in self.clients:
            c.close()
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return False

    def _read_log(self):
        for chunk in iter(lambda: self.proc.stdout.read1(65536), b""):
            self.log += chunk
            del self.log[:-65536]
        self.proc.stdout.close()

    def alive(self):
        return self.proc.poll() is None

    def send(self, data):
        if isinstance(data, str):
            data = data.encode("ascii")
        self.udp.sendto(data, ("127.0.0.1", self.udp_port))

    def http_get(self, path):
        with urllib.request.urlopen("http://127.0.0.1:%d%s" % (self.http_port, path), timeout=5) as r:
            return r.read().decode()

    def state(self):
        return json.loads(self.http_get("/api/state"))

    def metrics(self):
        out = {}
        # Ship 0 alone: the series without the ship label every ship's carry in /metrics.
        for line in self.http_get("/metrics?ship=0").splitlines():
            if line and not line.startswith("#"):
                k, v = line.rsplit(" ", 1)
                out[k] = float(v)
        return out

    def wait_for(self, predicate, timeout=10.0, what="condition"):
        deadline = time.time() + timeout
        while time.time() < deadline:
            s = self.state()
            if predicate(s):
                return s
            time.sleep(0.05)
        raise AssertionError("timed out waiting for %s; last state %s" % (what, self.state()))

    def pings(self):
        """Pings ship 0 has finished (echotwin_pings_total: counted once the sounding is set)."""
        return self.metrics()["echotwin_pings_total"]

    def wait_pings(self, count, interval_s=PING_INTERVAL_S, what=None):
        """Waits until ship 0 has finished `count` pings in all (its /metrics); returns how many.
        The bound is pings_wait_s of the pings still to come."""
        now = self.pings()
        deadline = time.time() + pings_wait_s(max(0, count - now), interval_s)
        while now < count:
            if time.time() > deadline:
                raise AssertionError("timed out waiting for %s: %d of %d pings; last state %s"
                                     % (what or "pings", now, count, self.state()))
            time.sleep(0.05)
            now = self.pings()
        return now

    def connect_echogram(self, timeout=5, info=True):
        """A raw TCP socket on the echogram port (Ping protocol frames). With info, it has asked for
        our private echotwin_ping_info (30100), which the port sends only on request
        (continuous_start, docs/protocol.md), and the frames up to the ack are read off: every ping
        that follows carries 1300, 1308 and 30100."""
        s = socket.create_connection(("127.0.0.1", self.echo_port), timeout=timeout)
        self.clients.append(s)
        if info:
            ask_echogram_info(s)
        return s

    def connect_nmea(self):
        s = socket.create_connection(("127.0.0.1", self.tcp_port), timeout=5)
        f = s.makefile("r", encoding="ascii", newline="\r\n")
        s.close()  # the file object keeps the connection open until it is closed
        self.clients.append(f)
        return f


def ask_echogram_info(sock, timeout=10.0):
    """Sends continuous_start(30100) and reads whole frames, byte-exact, up to its ack."""
    body = b"BR" + struct.pack("<HHBB", 2, 1400, 0, 1) + struct.pack("<H", 30100)
    sock.sendall(body + struct.pack("<H", sum(body) & 0xFFFF))

    def exactly(n):
        out = b""
        while len(out) < n:
            chunk = sock.recv(n - len(out))
            if not chunk:
                raise AssertionError("echogram port closed before the ack of continuous_start")
            out += chunk
        return out

    deadline = time.time() + timeout
    while time.time() < deadline:
        head = exactly(8)
        if head[:2] != b"BR":
            raise AssertionError("echogram stream out of step: %r" % head)
        length, msg_id = struct.unpack("<HH", head[2:6])
        payload = exactly(length + 2)[:length]
        if msg_id in (1, 2) and struct.unpack("<H", payload[:2])[0] == 1400:
            assert msg_id == 1, "continuous_start(30100) refused: %r" % payload
            return
    raise AssertionError("no ack of continuous_start(30100)")


def read_until(reader, predicate, timeout=10.0):
    """Reads lines from a socket file until predicate(line) holds; returns that line."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        line = reader.readline()
        if not line:
            raise AssertionError("connection closed")
        if predicate(line):
            return line
    raise AssertionError("timed out")


class Feed(threading.Thread):
    """Sends datagrams to one or more daemons from a thread, a round every period_s, until stopped
    (or for duration_s). A round is, by default, GGA at `pos` stamped with the wall clock's time
    of day (whole seconds) and HDT `heading_deg`, in one datagram; `pos` may change while it runs,
    None sends nothing. `round_fn(t)` gives a round of its own: a list of datagrams for wall time
    t, sent one by one with gap_s between them. Every datagram sent (to all daemons) is kept in
    `sent`. As a context manager it starts on entry and is stopped and joined on exit."""

    def __init__(self, *daemons, pos=None, heading_deg=0.0, period_s=0.2, round_fn=None, gap_s=0.0,
                 duration_s=None):
        super().__init__(daemon=True)
        self.daemons, self.pos, self.heading_deg = daemons, pos, heading_deg
        self.period_s, self.round_fn, self.gap_s, self.duration_s = period_s, round_fn, gap_s, duration_s
        self.sent = []
        self._stop_event = threading.Event()

    def round(self, t):
        if self.round_fn is not None:
            return self.round_fn(t)
        if self.pos is None:
            return []
        return [gga(self.pos[0], self.pos[1], time.strftime("%H%M%S.00", time.gmtime(t))) + hdt(self.heading_deg)]

    def run(self):
        end = time.time() + self.duration_s if self.duration_s is not None else None
        while not self._stop_event.is_set() and (end is None or time.time() < end):
            for dgram in self.round(time.time()):
                for d in self.daemons:
                    d.send(dgram)
                self.sent.append(dgram)
                if self.gap_s:
                    self._stop_event.wait(self.gap_s)
            self._stop_event.wait(self.period_s)

    def stop(self, timeout=2.0):
        self._stop_event.set()
        if self.is_alive():
            self.join(timeout)

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()
        return False


def depth_field(line):
    """The first field of a depth sentence (DPT's depth, DBT's feet...) as a float, None when empty."""
    f = line.split("*")[0].split(",")
    return float(f[1]) if len(f) > 1 and f[1] else None


class NmeaLines(threading.Thread):
    """A client of the daemon's NMEA TCP output that reads from a thread from the moment it is made
    (it connects and starts at once): every line with its arrival time, in `got` as (t, line)."""

    def __init__(self, d):
        super().__init__(daemon=True)
        self.reader = d.connect_nmea()
        self.got = []
        self.start()

    def run(self):
        while True:
            try:
                line = self.reader.readline()
            except (OSError, ValueError):
                return
            if not line:
                return
            self.got.append((time.time(), line))

    def lines(self, marker):
        """The lines containing `marker` (e.g. "ALR,"), stripped, in arrival order."""
        return [l.strip() for _, l in list(self.got) if marker in l]

    def depths(self, kind="DPT"):
        """(arrival time, depth or None) of every `kind` sentence so far."""
        return [(t, depth_field(l)) for t, l in list(self.got) if kind + "," in l]

    def after(self, t0, n=1, timeout=8.0, kind="DPT", poll_s=0.05):
        """The depths of the first n `kind` sentences that arrived at or after t0 (None: an empty
        depth field), waiting up to `timeout` from now for them."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            v = [x for t, x in self.depths(kind) if t >= t0]
            if len(v) >= n:
                return v[:n]
            time.sleep(poll_s)
        raise AssertionError("no %s after the change: %s" % (kind, self.depths(kind)[-5:]))
