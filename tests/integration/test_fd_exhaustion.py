"""Issue 18 item 4: running out of connections or descriptors is not a busy loop.

The daemon runs under `prlimit --nofile=256:256`; 1000 TCP connections come from 20 loopback
addresses (50 each, inside the per-address limit of 64) to its NMEA port.

- With the default global limit (256 - 64 = 192 connections on every port together) the daemon
  never runs out of descriptors: connections over the limit are closed at once, a new HTTP
  connection gets a 503, and the clients already connected (an NMEA reader, a keep-alive HTTP
  connection) are served throughout.
- With limits.max_connections set above the descriptor limit, accept() does fail with EMFILE: the
  accept loop sheds the newest connection on its reserved descriptor and pauses, instead of trying
  again at once (which was 100 % CPU and "accept: Too many open files" at 9 MB/s).

In both the daemon's CPU stays low and its log grows by kilobytes, not megabytes.
"""

import http.client
import json
import os
import shutil
import socket
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

NOFILE = 256
CONNECTIONS = 1000
SOURCES = 20  # 127.0.1.1 .. 127.0.1.20: 50 each, inside the per-address limit (64)
WINDOW_S = 3.0
# The busy loop this replaces took a whole core (1.0); the daemon's own pinging of the embedded
# scene takes a few per cent. A third of a core leaves room for a loaded CI machine.
MAX_CPU_FRACTION = 0.35
# "Kilobytes, not megabytes": the loop wrote 9 MB/s; one rate-limited line per port per 10 s plus
# start-up lines is well under this.
MAX_LOG_GROWTH_BYTES = 32 * 1024


class CountingDaemon(h.Daemon):
    """The harness daemon under prlimit, counting every byte of its log."""

    def __init__(self, *args):
        super().__init__(*args)
        self.args = ["prlimit", "--nofile=%d:%d" % (NOFILE, NOFILE)] + self.args
        self.log_bytes = 0

    def _read_log(self):
        for chunk in iter(lambda: self.proc.stdout.read1(65536), b""):
            self.log_bytes += len(chunk)
            self.log += chunk
            del self.log[:-65536]
        self.proc.stdout.close()


def cpu_s(pid):
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def flood(port):
    """CONNECTIONS non-blocking connects from SOURCES loopback addresses; returns the sockets."""
    socks = []
    for i in range(CONNECTIONS):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.bind(("127.0.1.%d" % (1 + i % SOURCES), 0))
        s.setblocking(False)
        try:
            s.connect(("127.0.0.1", port))
        except BlockingIOError:
            pass
        except OSError:
            s.close()
            continue
        socks.append(s)
    return socks


def nmea_reader(d, stop, got):
    f = d.connect_nmea()
    while not stop.is_set():
        try:
            line = f.readline()
        except (OSError, ValueError):
            return
        if not line:
            return
        if "DPT" in line:
            got.append(time.time())


def run(d, expect_503):
    pid = d.proc.pid
    # Clients there before the flood.
    stop, got = threading.Event(), []
    reader = threading.Thread(target=nmea_reader, args=(d, stop, got), daemon=True)
    reader.start()
    keep = http.client.HTTPConnection("127.0.0.1", d.http_port, timeout=5)
    keep.request("GET", "/api/state")
    assert keep.getresponse().read()
    time.sleep(1.5)
    assert got, "the NMEA reader got no DPT before the flood"

    log0, cpu0, t0 = d.log_bytes, cpu_s(pid), time.time()
    socks = flood(d.tcp_port)
    time.sleep(WINDOW_S)
    cpu_fraction = (cpu_s(pid) - cpu0) / (time.time() - t0)
    growth = d.log_bytes - log0
    assert d.alive(), "the daemon died"
    assert cpu_fraction < MAX_CPU_FRACTION, "daemon CPU %.2f of a core during the flood" % cpu_fraction
    assert growth < MAX_LOG_GROWTH_BYTES, "log grew by %d bytes during the flood" % growth

    # Existing clients are still served: DPT keeps coming, the keep-alive connection answers.
    n = len(got)
    keep.request("GET", "/api/state")
    r = keep.getresponse()
    assert r.status == 200, r.status
    state = json.loads(r.read())
    assert "input" in state
    time.sleep(1.5)
    assert len(got) > n, "the NMEA reader got nothing during the flood"

    refused_cleanly = None
    if expect_503:
        # A new connection is refused cleanly and at once: a 503 saying why, then the close.
        s = socket.create_connection(("127.0.0.1", d.http_port), timeout=3)
        s.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        answer = b""
        while True:
            chunk = s.recv(4096)
            if not chunk:
                break
            answer += chunk
        s.close()
        refused_cleanly = answer.split(b"\r\n", 1)[0]
        assert refused_cleanly.startswith(b"HTTP/1.1 503"), answer
    keep.request("GET", "/metrics")
    metrics = keep.getresponse().read().decode()
    keep.close()
    for s in socks:
        s.close()
    stop.set()
    assert d.alive(), "the daemon died"
    # After the flood new clients are served again.
    time.sleep(0.5)
    assert "input" in d.state()
    m = {l.rsplit(" ", 1)[0]: float(l.rsplit(" ", 1)[1]) for l in metrics.splitlines() if l and not l.startswith("#")}
    return cpu_fraction, growth, m


def main():
    if not shutil.which("prlimit"):
        print("prlimit (util-linux) is not installed; skipped")
        sys.exit(77)
    try:
        s = socket.socket()
        s.bind(("127.0.1.1", 0))
        s.close()
    except OSError as e:
        print("cannot bind 127.0.1.1 here (%s); skipped" % e)
        sys.exit(77)

    # 1. The default global limit: under the descriptor limit, so over it connections are refused.
    with CountingDaemon() as d:
        cpu, growth, m = run(d, expect_503=True)
        assert m["echotwin_connections_max"] == NOFILE - 64, m["echotwin_connections_max"]
        assert m["echotwin_connections_refused_global_total"] > 0, m
        assert m["echotwin_connections_open"] <= NOFILE - 64
        print("default limit: cpu %.3f of a core, log +%d B, %d refused over the global limit" %
              (cpu, growth, m["echotwin_connections_refused_global_total"]))

    # 2. A limit above the descriptor limit: accept() fails with EMFILE and must not spin.
    with tempfile.TemporaryDirectory() as tmp:
        cfg = os.path.join(tmp, "d.json")
        with open(cfg, "w") as f:
            json.dump({"schema": "echotwin.daemon/1", "limits": {"max_connections": 5000}}, f)
        with CountingDaemon("--config", cfg) as d:
            cpu, growth, m = run(d, expect_503=False)
            assert m["echotwin_accept_errors_total"] > 0, "no EMFILE was hit: the test did not test the fallback"
            print("EMFILE: cpu %.3f of a core, log +%d B, %d accept errors, %d shed" %
                  (cpu, growth, m["echotwin_accept_errors_total"], m["echotwin_connections_shed_total"]))
    print("test_fd_exhaustion: ok")


if __name__ == "__main__":
    main()
