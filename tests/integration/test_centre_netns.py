"""A simulator centre of several hosts, on one machine (issue 19 item 5, docs/operations.md "A centre
across hosts"): three network namespaces, each a host with its own stack and one address on a LAN
(veth pairs to one bridge), two daemon hosts (ships OWN1 and OWN2) and an instructor station (the
`echotwin bus` tools). Cyclone DDS runs with the shipped deploy/cyclonedds-centre.xml: interface
eth0, multicast on, no peer list, so the hosts can only find each other by SPDP multicast on the
LAN.

Checks: SPDP multicast from each host's LAN address is on the wire (a listener on the bridge);
own-ship state from the instructor host moves each ship on its own host (HTTP from the LAN);
soundings of both ships arrive at the instructor keyed by ship with each daemon's own depth; an
instructor command (transducer failure) reaches OWN2 on its host, blanks the depth of its NMEA DPT
and leaves OWN1's alone; OWN2's host cut off (its link down) leaves OWN1 sounding and obeying
commands, and once the link is back OWN2's soundings and commands cross again.

Needs root and network namespaces (exits 77 with the reason otherwise). The namespaces, links and
processes are removed on every exit, failure included.
"""

import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

sys.path.insert(0, os.path.dirname(__file__))
from echotwin_harness import BIN  # noqa: E402

CLI = os.path.join(BIN, "echotwin")
DAEMON = os.path.join(BIN, "echotwind")
TOKEN = "centre-instructor-token"  # the centre's shared control token
DEPLOY = os.path.join(os.path.dirname(__file__), "..", "..", "deploy")

# Two points of the embedded world with depths some 20 m apart (docs/scene.md: the regional slope).
P1 = (50.1000, -10.1300)
P2 = (50.1000, -10.0650)

# Addresses from 198.18.0.0/15, the range set aside for benchmarking network devices (RFC 2544),
# so the LAN never clashes with a network this machine is on. One /24 per run.
SUBNET = "198.18.%d" % (1 + os.getpid() % 250)
HOSTS = {"ship1": 1, "ship2": 2, "instr": 3}
OBSERVER = 254  # the test's own address on the bridge: it reads HTTP and NMEA as a console would
# A domain of our own (201..232): other bus tests use 1..200, and Cyclone's discovery multicast port
# 7400 + 250 x domain (DDSI-RTPS 2.2 §9.6.1.1, PB 7400, DG 250, d0 0) is then ours to listen on.
DOMAIN = 201 + os.getpid() % 32
PARTITION = "centre-%d" % os.getpid()
SPDP_GROUP = "239.255.0.1"  # DDSI-RTPS 2.2 §9.6.1.4.1, the default SPDP multicast address
SPDP_PORT = 7400 + 250 * DOMAIN
NMEA_PORT, ECHOGRAM_PORT, HTTP_PORT = 10110, 10111, 8080  # every host has its own port space


def skip(why):
    print("SKIP: " + why)
    sys.exit(77)


def run(*args, check=True):
    r = subprocess.run(list(args), capture_output=True, text=True, timeout=20)
    if check and r.returncode != 0:
        raise RuntimeError("%s: %s" % (" ".join(args), r.stderr.strip()))
    return r


class Centre:
    """The bridge, three namespaces with one veth each, and every process started in them."""

    def __init__(self):
        tag = "%05d" % (os.getpid() % 100000)
        self.ns = {h: "etw%s-%s" % (tag, h) for h in HOSTS}
        self.bridge = "etb%s" % tag
        self.link = {h: "etv%s%d" % (tag, i) for h, i in HOSTS.items()}  # the host side of each cable
        self.procs = []

    def addr(self, host):
        return "%s.%d" % (SUBNET, HOSTS[host])

    def build(self):
        # IGMP snooping off: the bridge floods multicast as a switch without a querier would; a
        # centre's switch that snoops needs an IGMP querier on the LAN (docs/operations.md).
        run("ip", "link", "add", self.bridge, "type", "bridge", "mcast_snooping", "0")
        run("ip", "addr", "add", "%s.%d/24" % (SUBNET, OBSERVER), "dev", self.bridge)
        run("ip", "link", "set", self.bridge, "up")
        for host, ns in self.ns.items():
            run("ip", "netns", "add", ns)
            run("ip", "link", "add", self.link[host], "type", "veth", "peer", "name", "eth0", "netns", ns)
            run("ip", "link", "set", self.link[host], "master", self.bridge, "up")
            run("ip", "-n", ns, "addr", "add", self.addr(host) + "/24", "dev", "eth0")
            run("ip", "-n", ns, "link", "set", "lo", "up")
            run("ip", "-n", ns, "link", "set", "eth0", "up")

    def cable(self, host, up):
        """Plugs in or pulls the host's cable: its end at the bridge goes up or down."""
        run("ip", "link", "set", self.link[host], "up" if up else "down")

    def start(self, host, *args, **kw):
        p = subprocess.Popen(["ip", "netns", "exec", self.ns[host]] + list(args), **kw)
        self.procs.append(p)
        return p

    def run_in(self, host, *args, timeout=30):
        return subprocess.run(["ip", "netns", "exec", self.ns[host]] + list(args), capture_output=True, text=True,
                              timeout=timeout)

    def tear_down(self):
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for ns in self.ns.values():
            run("ip", "netns", "del", ns, check=False)  # takes its end of the veth, and so the pair, with it
        run("ip", "link", "del", self.bridge, check=False)


class SpdpListener:
    """Joins the SPDP group on the bridge and keeps the source address of every RTPS datagram."""

    def __init__(self, centre):
        self.sources = set()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_BINDTODEVICE, centre.bridge.encode())
        self.sock.bind((SPDP_GROUP, SPDP_PORT))
        mreq = struct.pack("4s4s", socket.inet_aton(SPDP_GROUP), socket.inet_aton("%s.%d" % (SUBNET, OBSERVER)))
        self.sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
        self.sock.settimeout(0.2)
        self.running = True
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def _loop(self):
        while self.running:
            try:
                data, (src, _) = self.sock.recvfrom(65536)
            except socket.timeout:
                continue
            except OSError:
                return
            if data[:4] == b"RTPS":  # DDSI-RTPS 2.2 §8.3.3.1: every message starts with "RTPS"
                self.sources.add(src)

    def close(self):
        self.running = False
        self.thread.join(2)
        self.sock.close()


def http_state(centre, host, path="/api/state"):
    url = "http://%s:%d%s" % (centre.addr(host), HTTP_PORT, path)
    with urllib.request.urlopen(url, timeout=3) as r:
        return json.loads(r.read())


def wait_for(what, predicate, timeout=15.0):
    deadline = time.time() + timeout
    last = None
    while time.time() < deadline:
        try:
            last = predicate()
            if last:
                return last
        except OSError as e:
            last = e
        time.sleep(0.1)
    raise AssertionError("timed out waiting for %s (last: %r)" % (what, last))


def near(state, point, tol_deg=2e-4):
    return (state["lat_deg"] is not None and abs(state["lat_deg"] - point[0]) < tol_deg
            and abs(state["lon_deg"] - point[1]) < tol_deg)


def depth(state):
    return state["sounding"]["depth_below_transducer_m"]


class NmeaReader:
    """The daemon's NMEA TCP output, read from the LAN; keeps the depth field of each DPT."""

    def __init__(self, centre, host):
        self.sock = socket.create_connection((centre.addr(host), NMEA_PORT), timeout=5)
        self.dpt = []  # (receive time, depth field: None when blank)
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def _loop(self):
        for line in self.sock.makefile("r", encoding="ascii", errors="replace", newline="\r\n"):
            if line[3:6] == "DPT":
                field = line.split(",")[1]
                self.dpt.append((time.time(), float(field) if field else None))

    def since(self, t):
        return [d for at, d in self.dpt if at > t]

    def close(self):
        self.sock.close()


def main():
    if os.geteuid() != 0:
        skip("network namespaces need root (id -u is %d)" % os.geteuid())
    if not shutil.which("ip"):
        skip("no ip(8) here (Debian iproute2, which scripts/setup installs)")
    probe = "etwprobe%d" % os.getpid()
    r = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if r.returncode != 0:
        skip("network namespaces cannot be made here: " + r.stderr.strip())
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    out = subprocess.run([DAEMON, "--help"], capture_output=True, text=True, timeout=10).stdout
    if "--bus-domain" not in out:
        skip("this build has no DDS bus (Cyclone DDS not found at configure time)")

    t_start = time.time()
    # A SIGTERM (ctest's timeout) unwinds through the finally below like any failure.
    signal.signal(signal.SIGTERM, lambda *_: (print("SIGTERM: taking the centre down", flush=True), sys.exit(1)))
    centre = Centre()
    listener = None
    readers = []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            centre.build()
            listener = SpdpListener(centre)
            # The shipped centre configuration, as it stands: the namespaces' interface is eth0.
            os.environ["CYCLONEDDS_URI"] = "file://" + os.path.abspath(os.path.join(DEPLOY, "cyclonedds-centre.xml"))
            bus = ["--domain", str(DOMAIN), "--partition", PARTITION]
            for host, ship in (("ship1", "OWN1"), ("ship2", "OWN2")):
                config = os.path.join(tmp, ship + ".json")
                with open(config, "w") as f:
                    # Instructor commands on the bus are signed with the control token (docs/operations.md).
                    json.dump({"schema": "echotwin.daemon/1", "control_token": TOKEN, "ships": [{"id": ship}]}, f)
                a = centre.addr(host)
                centre.start(host, DAEMON, "--config", config, "--bus-domain", str(DOMAIN), "--bus-partition", PARTITION,
                             "--nmea-in", "udp://%s:%d" % (a, NMEA_PORT), "--nmea-out", "tcp://%s:%d" % (a, NMEA_PORT),
                             "--echogram-out", "tcp://%s:%d" % (a, ECHOGRAM_PORT), "--http", "%s:%d" % (a, HTTP_PORT),
                             "--log-level", "error")
            for host in ("ship1", "ship2"):
                wait_for(host + " answering HTTP on the LAN", lambda: http_state(centre, host))

            # 1. Own-ship state from the instructor host moves each ship on its own host.
            for ship, (lat, lon), heading in (("OWN1", P1, 90), ("OWN2", P2, 270)):
                centre.start("instr", CLI, "bus", "state", *bus, "--ship", ship, "--lat", str(lat), "--lon", str(lon),
                             "--heading", str(heading), "--rate-hz", "5", "--duration-s", "120", "--token", TOKEN,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            s1 = wait_for("OWN1 at P1 from the instructor host",
                          lambda: (lambda s: s if near(s, P1) and depth(s) is not None else None)(http_state(centre, "ship1")))
            s2 = wait_for("OWN2 at P2 from the instructor host",
                          lambda: (lambda s: s if near(s, P2) and depth(s) is not None else None)(http_state(centre, "ship2")))
            assert s1["heading_deg"] == 90.0 and s2["heading_deg"] == 270.0, (s1["heading_deg"], s2["heading_deg"])
            assert s1["input"]["datagrams"] == 0 and s2["input"]["datagrams"] == 0  # no NMEA came: the bus moved them
            d1, d2 = depth(s1), depth(s2)
            assert abs(d1 - d2) > 5.0, (d1, d2)
            print("state crossed hosts: OWN1 %.2f m, OWN2 %.2f m below transducer (t=%.1f s)" % (d1, d2, time.time() - t_start))

            # Discovery was by SPDP multicast on the LAN, from every host's own address.
            want = {centre.addr(h) for h in HOSTS}
            wait_for("SPDP multicast from every host", lambda: want <= listener.sources, timeout=5)
            print("SPDP multicast on the LAN from %s" % ", ".join(sorted(listener.sources)))

            def tap(duration_s):
                r = centre.run_in("instr", CLI, "bus", "tap", *bus, "--topic", "sounding", "--duration-s", str(duration_s),
                                  timeout=duration_s + 20)
                assert r.returncode == 0, r.stderr
                return [json.loads(line) for line in r.stdout.splitlines()]

            def command(ship, name, args):
                r = centre.run_in("instr", CLI, "bus", "command", *bus, "--ship", ship, name, "--args", json.dumps(args),
                                  "--token", TOKEN, "--wait-s", "5")
                return r.returncode, [json.loads(line) for line in r.stdout.splitlines()], r.stderr

            # 2. Soundings of both ships reach the instructor, each with its own daemon's depth.
            started = time.time()
            lines = tap(2.0)
            live = {}
            for l in lines:
                if l["source_timestamp_s"] > started and l["depth_below_transducer_m"] is not None:
                    live.setdefault(l["ship_id"], []).append(l["depth_below_transducer_m"])
            assert set(live) == {"OWN1", "OWN2"}, set(live)
            for ship, want_m in (("OWN1", d1), ("OWN2", d2)):
                assert len(live[ship]) >= 2, (ship, live[ship])  # 2 pings/s for 2 s
                assert all(abs(d - want_m) < 0.5 for d in live[ship]), (ship, want_m, live[ship])
            print("instructor tap: %d OWN1 and %d OWN2 soundings in 2 s" % (len(live["OWN1"]), len(live["OWN2"])))

            # 3. An instructor command crosses to OWN2's host: its NMEA DPT goes blank, OWN1's does not.
            readers = [NmeaReader(centre, "ship1"), NmeaReader(centre, "ship2")]
            wait_for("DPT with a depth from both ships",
                     lambda: all(any(d is not None for d in r.since(started)) for r in readers))
            rc, results, err = command("OWN2", "transducer_failure", {"failed": True})
            assert rc == 0 and len(results) == 1 and results[0]["ship_id"] == "OWN2" and results[0]["ok"], (rc, results, err)
            failed_at = time.time()
            # Blank after three ping intervals (server/pipeline.hpp current_sounding): 1.5 s at 2 Hz.
            wait_for("OWN2's DPT depth blank", lambda: readers[1].since(failed_at) and readers[1].since(failed_at)[-1] is None,
                     timeout=8)
            assert http_state(centre, "ship2", "/api/settings")["ping_enabled"] is False
            blank_at = time.time()
            wait_for("OWN1's DPT still sounding", lambda: any(d is not None for d in readers[0].since(blank_at)), timeout=5)
            assert all(abs(d - d1) < 0.5 for d in readers[0].since(failed_at) if d is not None), readers[0].since(failed_at)
            assert http_state(centre, "ship1", "/api/settings")["ping_enabled"] is True
            rc, results, err = command("OWN2", "transducer_failure", {"failed": False})
            assert rc == 0 and results[0]["ok"], (rc, results, err)
            cleared_at = time.time()
            wait_for("OWN2's DPT depth back", lambda: any(d is not None for d in readers[1].since(cleared_at)), timeout=8)
            print("transducer failure on OWN2 from the instructor: its DPT went blank and came back; OWN1 sounded on")
            for r in readers:
                r.close()
            readers = []

            # 4. OWN2's host cut off: OWN1 goes on and obeys; with the link back, OWN2 crosses again.
            # The cut is shorter than the participant lease (Cyclone's 10 s default), so the
            # participants stay matched and traffic resumes without a new discovery round.
            centre.cable("ship2", False)
            cut_at = time.time()
            lines = tap(2.0)
            during = {l["ship_id"] for l in lines if l["source_timestamp_s"] > cut_at}
            assert during == {"OWN1"}, during
            rc, results, err = command("OWN1", "sound_speed_error", {"error_mps": 0.0})
            assert rc == 0 and results[0]["ship_id"] == "OWN1" and results[0]["ok"], (rc, results, err)
            assert near(http_state(centre, "ship1"), P1)
            centre.cable("ship2", True)
            back_at = time.time()
            print("OWN2 cut off for %.1f s: the instructor saw OWN1 only and OWN1 obeyed" % (back_at - cut_at))
            wait_for("OWN2's soundings back at the instructor",
                     lambda: any(l["ship_id"] == "OWN2" and l["source_timestamp_s"] > back_at for l in tap(1.0)), timeout=10)
            rc, results, err = command("OWN2", "sound_speed_error", {"error_mps": 0.0})
            assert rc == 0 and results[0]["ship_id"] == "OWN2" and results[0]["ok"], (rc, results, err)
            print("link back: OWN2's soundings and commands cross again (%.1f s after)" % (time.time() - back_at))
            for p in centre.procs[:2]:
                assert p.poll() is None, "a daemon died"
    finally:
        for r in readers:
            r.close()
        if listener:
            listener.close()
        centre.tear_down()
    print("ok (%.1f s)" % (time.time() - t_start))
    return 0


if __name__ == "__main__":
    sys.exit(main())
