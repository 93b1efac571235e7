"""/metrics keeps Prometheus' rules on a live daemon with two ships: `promtool check metrics` (Debian
`prometheus`) finds nothing to say of one scrape; every family is one group with one TYPE line
(echotwin_clients was once split in two); every ship is in the one scrape under its `ship` label
with its own counts; echotwin_build_info names the build; the process_* families agree with
/proc/PID; the ping-duration histogram is cumulative and counts every ping. /metrics?ship=ID is
that ship alone, without the label (docs/operations.md "Metrics").

Skipped (77) where promtool is not installed.
"""

import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

SAMPLE = re.compile(r'^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{(.*)\})? (\S+)$')


def parse(text):
    """[(name, {label: value}, value)], and the families in the order their TYPE lines came."""
    samples, types = [], []
    for line in text.splitlines():
        if line.startswith("# TYPE "):
            _, _, name, kind = line.split(" ")
            types.append((name, kind))
        elif line and not line.startswith("#"):
            m = SAMPLE.match(line)
            assert m, "not a sample line: %r" % line
            labels = dict(re.findall(r'(\w+)="((?:[^"\\]|\\.)*)"', m.group(3) or ""))
            samples.append((m.group(1), labels, float(m.group(4))))
    return samples, types


def family_of(name, kinds):
    for suffix in ("_bucket", "_sum", "_count"):
        if name.endswith(suffix) and kinds.get(name[: -len(suffix)]) == "histogram":
            return name[: -len(suffix)]
    return name


def value(samples, name, **labels):
    found = [v for n, l, v in samples if n == name and l == labels]
    assert len(found) == 1, "%s%s: %d samples" % (name, labels, len(found))
    return found[0]


def project_version():
    with open(os.path.join(h.TESTS, "..", "CMakeLists.txt")) as f:
        return re.search(r"project\(echotwin VERSION ([0-9.]+)", f.read()).group(1)


def main():
    if not shutil.which("promtool"):
        print("skipped: promtool not found (apt-get install prometheus)")
        sys.exit(77)
    ins = [h.free_port(socket.SOCK_DGRAM), h.free_port(socket.SOCK_DGRAM)]
    echo = [h.free_port(), h.free_port()]
    http = h.free_port()
    with tempfile.TemporaryDirectory() as tmp:
        cfg = os.path.join(tmp, "two.json")
        with open(cfg, "w") as f:
            json.dump({"schema": "echotwin.daemon/1", "http": "127.0.0.1:%d" % http,
                       "ships": [{"id": "OWN1", "nmea_in": "udp://127.0.0.1:%d" % ins[0], "nmea_out": [],
                                  "echogram_out": "tcp://127.0.0.1:%d" % echo[0]},
                                 {"id": "OWN2", "nmea_in": "udp://127.0.0.1:%d" % ins[1], "nmea_out": [],
                                  "echogram_out": "tcp://127.0.0.1:%d" % echo[1]}]}, f)
        started = time.time()
        p = subprocess.Popen([os.path.join(h.BIN, "echotwind"), "--config", cfg, "--log-level", "warn"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        get = lambda path: urllib.request.urlopen("http://127.0.0.1:%d%s" % (http, path), timeout=5).read().decode()
        client = None
        try:
            deadline = time.time() + 20
            while True:
                try:
                    get("/api/state")
                    break
                except OSError:
                    assert p.poll() is None and time.time() < deadline, "echotwind did not come up"
                    time.sleep(0.05)
            tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            lat, lon = h.to_geo(0.0, 0.0)
            sent = {"OWN1": 3, "OWN2": 5}  # different counts, so a label swapped between ships shows
            for port, ship in zip(ins, ("OWN1", "OWN2")):
                for _ in range(sent[ship]):
                    tx.sendto((h.gga(lat, lon) + h.hdt(90.0)).encode(), ("127.0.0.1", port))
            tx.close()
            client = socket.create_connection(("127.0.0.1", echo[1]), timeout=5)

            deadline = time.time() + 20
            while True:
                samples, types = parse(get("/metrics"))
                try:
                    ok = all(value(samples, "echotwin_pings_total", ship=s) >= 2 for s in sent) and all(
                        value(samples, "echotwin_input_datagrams_total", ship=s) == n for s, n in sent.items()) and \
                        value(samples, "echotwin_clients", ship="OWN2", kind="echogram") == 1
                except AssertionError:
                    ok = False
                if ok:
                    break
                assert time.time() < deadline, "the ships did not ping or count their input"
                time.sleep(0.2)
            text = get("/metrics")
            scraped = time.time()

            # promtool: the format and Prometheus' naming rules, on the live scrape.
            r = subprocess.run(["promtool", "check", "metrics"], input=text, capture_output=True, text=True, timeout=30)
            assert r.returncode == 0 and not (r.stdout + r.stderr).strip(), \
                "promtool check metrics (rc %d):\n%s%s" % (r.returncode, r.stdout, r.stderr)

            samples, types = parse(text)
            kinds = dict(types)
            # One TYPE per family, and each family's samples in one unbroken group.
            names = [n for n, _ in types]
            assert len(names) == len(set(names)), "a family declared twice: %s" % sorted(
                n for n in names if names.count(n) > 1)
            seen, current = set(), None
            for name, _, _ in samples:
                fam = family_of(name, kinds)
                assert fam in kinds, "sample %s of no declared family" % name
                if fam != current:
                    assert fam not in seen, "family %s split in two groups" % fam
                    seen.add(fam)
                    current = fam
            clients = [(l["ship"], l["kind"]) for n, l, _ in samples if n == "echotwin_clients"]
            assert sorted(clients) == [(s, k) for s in ("OWN1", "OWN2") for k in ("echogram", "nmea")], clients

            # Both ships in the one scrape, each with its own counts.
            for ship, n in sent.items():
                assert value(samples, "echotwin_input_datagrams_total", ship=ship) == n
            assert value(samples, "echotwin_clients", ship="OWN1", kind="echogram") == 0
            assert value(samples, "echotwin_ships") == 2
            # The consoles' counters belong to the HTTP server: once, with no ship label.
            assert value(samples, "echotwin_console_clients") == 0

            # The ping-duration histogram: cumulative buckets, +Inf = count = the ship's pings
            # (both are counted in the same step of a finished ping), sum = the engine seconds.
            for ship in sent:
                buckets = [(l["le"], v) for n, l, v in samples
                           if n == "echotwin_ping_duration_seconds_bucket" and l["ship"] == ship]
                assert buckets[-1][0] == "+Inf" and len(buckets) >= 2, buckets
                counts = [v for _, v in buckets]
                assert counts == sorted(counts), buckets
                bounds = [float(le) for le, _ in buckets[:-1]]
                assert bounds == sorted(bounds), buckets
                count = value(samples, "echotwin_ping_duration_seconds_count", ship=ship)
                assert counts[-1] == count == value(samples, "echotwin_pings_total", ship=ship)
                assert abs(value(samples, "echotwin_ping_duration_seconds_sum", ship=ship) -
                           value(samples, "echotwin_engine_seconds_total", ship=ship)) < 1e-9
            assert kinds["echotwin_ping_duration_seconds"] == "histogram"
            assert "echotwin_engine_seconds_per_ping" not in kinds  # the last-ping gauge it replaced

            # Build info: this source tree's version; dds="on" exactly when the daemon has the bus.
            info = [l for n, l, v in samples if n == "echotwin_build_info" and v == 1]
            assert len(info) == 1, info
            assert info[0]["version"] == project_version(), info
            help_text = subprocess.run([os.path.join(h.BIN, "echotwind"), "--help"], capture_output=True,
                                       text=True, timeout=10).stdout
            assert info[0]["dds"] == ("on" if "--bus-domain" in help_text else "off"), info

            # process_*: against /proc/PID, read by this test.
            start = value(samples, "process_start_time_seconds")
            # The kernel counts start time in clock ticks after boot and gives boot time in whole
            # seconds (proc(5)): 1 s of rounding, plus the time Popen took to exec.
            assert started - 1.5 <= start <= started + 1.5, (start, started)
            cpu = value(samples, "process_cpu_seconds_total")
            assert 0 < cpu <= (scraped - started) * os.cpu_count() + 0.1, cpu
            with open("/proc/%d/status" % p.pid) as f:
                rss_kb = int(re.search(r"VmRSS:\s+(\d+) kB", f.read()).group(1))
            rss = value(samples, "process_resident_memory_bytes")
            assert abs(rss - rss_kb * 1024) <= 0.25 * rss_kb * 1024, (rss, rss_kb)  # allocations between the reads
            fds = len(os.listdir("/proc/%d/fd" % p.pid))
            # Sockets: 2 inputs, 2 echogram listeners, 1 client, HTTP listener and this scrape's
            # connection, plus files and the event loop's descriptors: the same count within the
            # scrape connection that has come and gone.
            assert abs(value(samples, "process_open_fds") - fds) <= 2, (value(samples, "process_open_fds"), fds)
            assert value(samples, "process_max_fds") >= fds

            # ?ship=: that ship alone, no ship label.
            one, _ = parse(get("/metrics?ship=OWN2"))
            assert value(one, "echotwin_input_datagrams_total") == sent["OWN2"]
            assert not any("ship" in l for _, l, _ in one), "?ship= view carries ship labels"
            r = subprocess.run(["promtool", "check", "metrics"], input=get("/metrics?ship=OWN2"), capture_output=True,
                               text=True, timeout=30)
            assert r.returncode == 0 and not (r.stdout + r.stderr).strip(), r.stdout + r.stderr
            assert p.poll() is None
            print("promtool clean; %d families, %d samples, both ships labelled" % (len(types), len(samples)))
        finally:
            if client:
                client.close()
            p.terminate()
            p.wait(10)


if __name__ == "__main__":
    main()
