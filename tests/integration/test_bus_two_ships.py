"""The DDS bus across processes (issue 9, docs/protocol.md "DDS bus"): two echotwind daemons (ships
OWN1 and OWN2) and `echotwin bus` tools, all separate processes, on Cyclone DDS pinned to loopback
with multicast off (../shared/reference/charts-scale-style.md §2.4), on a domain and partition of
this run's own.

Checks: own-ship state published on the bus moves each ship (its /api/state) and only that ship;
soundings of both ships arrive keyed by ship and sensor id with each daemon's own depth; an
instructor command (transducer failure) stops one ship's pings and is answered on CommandResult;
the interference command switches another sounder's spikes into an L2 ship's echogram (seen in its
Ping-protocol water column) and off again; the scene command takes a ship from L1 to L2 with an
interferer and refuses what cannot change live (charts) and bad values, naming the key; a
tap started late, with no new pings on the bus, still gets the latest sounding of each ship
(transient-local); after SIGKILL of one daemon the other keeps pinging on the bus and still follows
bus state. Skips only when the build has no DDS bus.
"""

import json
import os
import queue
import signal
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(__file__))
from echotwin_harness import BIN, Daemon  # noqa: E402
import ping_protocol as pp  # noqa: E402

CLI = os.path.join(BIN, "echotwin")
DAEMON = os.path.join(BIN, "echotwind")

# Two points of the embedded world with depths some 20 m apart (docs/scene.md: the regional slope).
P1 = (50.1000, -10.1300)
P2 = (50.1000, -10.0650)

# Instructor commands and own-ship states on the bus are taken only when signed with the daemon's
# control token (server/bus/auth.hpp); test_bus_command_auth.py and test_bus_state_auth.py check
# the refusals.
TOKEN = "bus-exercise-token"

CYCLONE_XML = """<CycloneDDS><Domain id="any">
  <General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery>
</Domain></CycloneDDS>
"""


def has_bus():
    out = subprocess.run([DAEMON, "--help"], capture_output=True, text=True, timeout=10).stdout
    return "--bus-domain" in out


class Bus:
    """The bus coordinates of this run, and `echotwin bus` processes on it."""

    def __init__(self, tmp):
        xml = os.path.join(tmp, "cyclonedds.xml")
        with open(xml, "w") as f:
            f.write(CYCLONE_XML)
        os.environ["CYCLONEDDS_URI"] = "file://" + xml  # inherited by every process started below
        # A domain and partition of our own, so parallel test runs never see each other.
        self.domain = str(1 + os.getpid() % 200)
        self.partition = "test-bus-%d" % os.getpid()
        self.procs = []

    def args(self):
        return ["--domain", self.domain, "--partition", self.partition]

    def daemon_args(self):
        return ["--bus-domain", self.domain, "--bus-partition", self.partition, "--echogram-out", "tcp://127.0.0.1:0"]

    def state(self, ship, lat, lon, heading, *extra, token=TOKEN):
        # Signed with the daemons' token: a daemon with one takes only signed states (auth.hpp).
        p = subprocess.Popen([CLI, "bus", "state"] + self.args() +
                             ["--ship", ship, "--lat", str(lat), "--lon", str(lon), "--heading", str(heading),
                              "--rate-hz", "5", "--duration-s", "60"] + (["--token", token] if token else []) +
                             list(extra),
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        self.procs.append(p)
        return p

    def tap_until(self, done, *extra, timeout_s=20.0, quiet_s=0.0):
        """`echotwin bus tap` read line by line until done(lines) holds, then for quiet_s more (a
        check that nothing else comes); fails after timeout_s. A tap joins the bus afresh, and
        on a loaded machine its discovery alone can take seconds: a tap of fixed length would
        then see too little."""
        p = subprocess.Popen([CLI, "bus", "tap"] + self.args() + ["--duration-s", str(timeout_s + quiet_s)] + list(extra),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines, end = [], None
        out = queue.Queue()
        reader = threading.Thread(target=lambda: [out.put(l) for l in p.stdout] + [out.put(None)], daemon=True)
        reader.start()
        try:
            deadline = time.time() + timeout_s
            while True:
                if end is None and done(lines):
                    end = time.time() + quiet_s
                now = time.time()
                if end is not None and now >= end:
                    return lines
                assert end is not None or now < deadline, \
                    "tap: condition not met in %.0f s; %d lines, the last: %s" % (timeout_s, len(lines), lines[-6:])
                try:
                    line = out.get(timeout=(end if end is not None else deadline) - now)
                except queue.Empty:
                    continue
                if line is None:  # the tap ended (its --duration-s)
                    assert end is not None, "tap ended: %s; %d lines: %s" % (p.stderr.read(), len(lines), lines[-6:])
                    return lines
                lines.append(json.loads(line))
        finally:
            if p.poll() is None:
                p.terminate()
            p.wait(10)

    def command(self, ship, name, args):
        r = subprocess.run([CLI, "bus", "command"] + self.args() +
                           ["--ship", ship, name, "--args", json.dumps(args), "--wait-s", "5", "--token", TOKEN],
                           capture_output=True, text=True, timeout=30)
        return r.returncode, [json.loads(line) for line in r.stdout.splitlines()], r.stderr

    def stop(self):
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()


def ship_config(tmp, ship_id):
    path = os.path.join(tmp, ship_id + ".json")
    with open(path, "w") as f:
        json.dump({"schema": "echotwin.daemon/1", "control_token": TOKEN, "ships": [{"id": ship_id}]}, f)
    return path


def l2_scene(tmp):
    """The embedded default scene at fidelity L2 (interference is an L2 phenomenon)."""
    with open(os.path.join(os.path.dirname(__file__), "..", "..", "scenes", "default.json")) as f:
        scene = json.load(f)
    scene["fidelity"] = "L2"
    path = os.path.join(tmp, "l2.json")
    with open(path, "w") as f:
        json.dump(scene, f)
    return path


def l1_scene(tmp):
    """The embedded default scene at fidelity L1 without its phenomena (the default scene runs at
    L2; this ship checks that interference is refused at L1 and that a scene change lifts it)."""
    with open(os.path.join(os.path.dirname(__file__), "..", "..", "scenes", "default.json")) as f:
        scene = json.load(f)
    scene["fidelity"] = "L1"
    scene.pop("phenomena", None)
    path = os.path.join(tmp, "l1.json")
    with open(path, "w") as f:
        json.dump(scene, f)
    return path


def water_column_peak_db(daemon, depth_m, pings=6):
    """Median over `pings` pings of the strongest displayed level (dB) between 1 m and 3 m above the
    bottom, from the daemon's Ping-protocol echogram (profile6_t power samples)."""
    sock = daemon.connect_echogram()
    try:
        r = pp.Reader(sock)
        peaks = []
        while len(peaks) < pings:
            _, _, _, payload = r.next_of({pp.PROFILE6}, timeout=15.0)
            p6 = pp.profile6(payload)
            n = len(p6["pwr_results"])
            if n == 0:
                continue
            step = p6["length_mm"] / 1000.0 / n
            lo, hi = int(1.0 / step), int((depth_m - 3.0) / step)
            span = p6["max_pwr_db"] - p6["min_pwr_db"]
            peaks.append(max(p6["min_pwr_db"] + span * v / 65535.0 for v in p6["pwr_results"][lo:hi]))
        return sorted(peaks)[len(peaks) // 2]
    finally:
        sock.close()


def near(state, point, tol_deg=2e-4):
    return (state["lat_deg"] is not None and abs(state["lat_deg"] - point[0]) < tol_deg
            and abs(state["lon_deg"] - point[1]) < tol_deg)


def depth(state):
    return state["sounding"]["depth_below_transducer_m"]


def main():
    if not has_bus():
        print("SKIP: this build has no DDS bus (Cyclone DDS not found at configure time)")
        return 0
    t_start = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        bus = Bus(tmp)
        try:
            with Daemon("--config", ship_config(tmp, "OWN1"), *bus.daemon_args(), scene=l1_scene(tmp)) as a, \
                 Daemon("--config", ship_config(tmp, "OWN2"), *bus.daemon_args(), scene=l2_scene(tmp)) as b:
                # 1. Own-ship state on the bus moves each ship, and only its own.
                bus.state("OWN1", P1[0], P1[1], 90)
                bus.state("OWN2", P2[0], P2[1], 270)
                sa = a.wait_for(lambda s: near(s, P1) and depth(s) is not None, what="OWN1 at P1 from the bus")
                sb = b.wait_for(lambda s: near(s, P2) and depth(s) is not None, what="OWN2 at P2 from the bus")
                assert sa["heading_deg"] == 90.0 and sb["heading_deg"] == 270.0, (sa["heading_deg"], sb["heading_deg"])
                assert a.state()["input"]["datagrams"] == 0  # nothing came over NMEA: the bus moved it
                da, db = depth(a.state()), depth(b.state())
                assert abs(da - db) > 5.0, (da, db)  # two clearly different seabeds
                print("bus state moved the ships: OWN1 %.2f m, OWN2 %.2f m below transducer" % (da, db))

                # 2. Soundings of both ships, keyed by ship and sensor, each with its own depth.
                def live_of_each(lines, n):
                    return all(len([l for l in lines if l["ship_id"] == ship and l["depth_below_transducer_m"] is not None]) >= n
                               for ship in ("OWN1", "OWN2"))

                lines = bus.tap_until(lambda ls: live_of_each(ls, 3), "--topic", "sounding")
                by_ship = {}
                for l in lines:
                    assert l["sensor_id"] == "ES1", l
                    by_ship.setdefault(l["ship_id"], []).append(l)
                assert set(by_ship) == {"OWN1", "OWN2"}, set(by_ship)
                for ship, want, point in (("OWN1", da, P1), ("OWN2", db, P2)):
                    live = [l for l in by_ship[ship] if l["depth_below_transducer_m"] is not None]
                    assert len(live) >= 3, (ship, len(by_ship[ship]))
                    assert all(abs(l["depth_below_transducer_m"] - want) < 0.5 for l in live[-3:]), (ship, want, live[-3:])
                    assert abs(live[-1]["lat_deg"] - point[0]) < 1e-3 and abs(live[-1]["lon_deg"] - point[1]) < 1e-3
                    nums = [l["ping_number"] for l in by_ship[ship]]
                    assert nums == sorted(nums) and len(set(nums)) == len(nums), nums
                print("tap: %d OWN1 and %d OWN2 soundings" % (len(by_ship["OWN1"]), len(by_ship["OWN2"])))

                # 3. An instructor command: a transducer failure on OWN1 only, answered per ship.
                # A live scene change: OWN1 (L1) goes to L2 with an interferer; the rest of a scene
                # (charts, ship, route) is refused, naming the key, and so is a bad value.
                rc, results, err = bus.command("OWN1", "interference", {"on": True})
                assert rc == 3 and not results[0]["ok"] and "L2" in results[0]["error"], (rc, results, err)
                rc, results, err = bus.command("OWN1", "scene", {"scene": {"charts": []}})
                assert rc == 3 and results[0]["error"].startswith("/scene/charts"), (rc, results, err)
                rc, results, err = bus.command("OWN1", "scene", {"scene": {"fidelity": "L9"}})
                assert rc == 3 and "/scene" in results[0]["error"] and "L9" in results[0]["error"], (rc, results, err)
                quiet1 = water_column_peak_db(a, da)
                rc, results, err = bus.command("OWN1", "scene", {"scene": {
                    "fidelity": "L2", "phenomena": {"interference": {"interval_s": 0.005, "level_db": 40}}}})
                assert rc == 0 and results[0]["ok"] and "L2" in results[0]["note"], (rc, results, err)
                noisy1 = water_column_peak_db(a, da)
                print("OWN1 water column peak: %.1f dB, after the scene change %.1f dB" % (quiet1, noisy1))
                assert noisy1 > quiet1 + 10.0, (quiet1, noisy1)
                rc, results, err = bus.command("OWN1", "transducer_failure", {"failed": True})
                assert rc == 0 and len(results) == 1 and results[0]["ship_id"] == "OWN1" and results[0]["ok"], (rc, results, err)
                rc, results, err = bus.command("OWN2", "interference", {"on": True, "colour": 1})
                assert rc == 3 and results[0]["error"].startswith("/colour"), (rc, results, err)
                rc, results, err = bus.command("OWN2", "interference", {"on": True, "interval_s": "often"})
                assert rc == 3 and results[0]["error"].startswith("/interval_s"), (rc, results, err)
                # Another sounder every 5 ms at a strong level: several of its pulses in every
                # receive window, drawn in the water column above the bottom.
                quiet = water_column_peak_db(b, db)
                rc, results, err = bus.command("OWN2", "interference", {"on": True, "interval_s": 0.005, "level_db": 40})
                assert rc == 0 and results[0]["ok"], (rc, results, err)
                noisy = water_column_peak_db(b, db)
                rc, results, err = bus.command("OWN2", "interference", {"on": False})
                assert rc == 0 and results[0]["ok"], (rc, results, err)
                quiet_again = water_column_peak_db(b, db)
                print("OWN2 water column peak: %.1f dB, interference on %.1f dB, off %.1f dB" % (quiet, noisy, quiet_again))
                assert noisy > quiet + 10.0 and quiet_again < noisy - 10.0, (quiet, noisy, quiet_again)
                rc, results, err = bus.command("OWN2", "settings", {"gain": 12})
                assert rc == 3 and results[0]["error"].startswith("/gain"), (rc, results, err)
                rc, results, err = bus.command("OWN2", "transducer_failure", {"failed": True})
                assert rc == 0 and results[0]["ok"], (rc, results, err)
                time.sleep(1.0)  # a ping already running when the command came lands before this

                # 4. A tap started late, with no pings on the bus any more, gets each ship's latest.
                last = {"OWN1": a.state()["sounding"], "OWN2": b.state()["sounding"]}
                # Both ships' samples, then a second with nothing more (2 pings/s would show).
                late = bus.tap_until(lambda ls: {l["ship_id"] for l in ls} >= {"OWN1", "OWN2"}, "--topic", "sounding",
                                     quiet_s=1.0)
                assert sorted(l["ship_id"] for l in late) == ["OWN1", "OWN2"], late  # one each: history, not live
                for l in late:
                    assert abs(l["t_s"] - last[l["ship_id"]]["t_s"]) < 1e-3, (l, last[l["ship_id"]])
                    assert l["rx_t_s"] - l["source_timestamp_s"] > 0.9, l  # written before the tap existed
                settings = bus.tap_until(lambda ls: {l["ship_id"] for l in ls} >= {"OWN1", "OWN2"},
                                         "--topic", "device_settings")
                assert {s["ship_id"]: s["settings"]["ping_enabled"] for s in settings} == {"OWN1": False, "OWN2": False}
                print("late tap got the latest sounding of each ship (transient-local)")
                for ship in ("OWN1", "OWN2"):
                    rc, results, err = bus.command(ship, "transducer_failure", {"failed": False})
                    assert rc == 0, (rc, results, err)

                # 4b. The panel's deep-water alarm (issue 20) goes out on the Alarm topic as the
                # shallow one does: the bus's settings command sets it 5 m above OWN2's bottom.
                rc, results, err = bus.command("OWN2", "settings", {"deep_alarm": True, "deep_alarm_depth_m": round(db - 5.0, 1)})
                assert rc == 0 and results[0]["ok"], (rc, results, err)
                b.wait_for(lambda s: s["alarms"]["deep"]["active"], what="OWN2's deep-water alarm")
                alarms = [l for l in bus.tap_until(lambda ls: {l["alarm_id"] for l in ls if l["ship_id"] == "OWN2"}
                                                   >= {"deep", "bottom_lost"}, "--topic", "alarm") if l["ship_id"] == "OWN2"]
                newest = {l["alarm_id"]: l for l in alarms}  # transient-local: the latest of each alarm
                assert newest.get("deep", {}).get("active") is True, alarms
                assert newest.get("bottom_lost", {}).get("active") is False, alarms
                print("bus: OWN2's deep-water alarm published (alarm_id deep)")

                # 5. Kill OWN1's daemon; OWN2 keeps pinging on the bus and following bus state.
                a.proc.send_signal(signal.SIGKILL)
                a.proc.wait(5)
                killed_at = time.time()
                after = bus.tap_until(lambda ls: len([l for l in ls if l["ship_id"] == "OWN2"
                                                      and l["source_timestamp_s"] > killed_at]) >= 4, "--topic", "sounding")
                own2 = [l for l in after if l["ship_id"] == "OWN2" and l["source_timestamp_s"] > killed_at]
                assert len(own2) >= 4, len(own2)
                assert all(abs(l["depth_below_transducer_m"] - db) < 0.5 for l in own2), own2
                assert not [l for l in after if l["ship_id"] == "OWN1" and l["source_timestamp_s"] > killed_at]
                # The same source (source id "BUS") now says OWN2 is 220 m further north.
                bus.procs[1].send_signal(signal.SIGTERM)
                bus.procs[1].wait(5)
                moved = (P2[0] + 0.002, P2[1])
                bus.state("OWN2", moved[0], moved[1], 0)
                b.wait_for(lambda s: near(s, moved), timeout=10, what="OWN2 moved after OWN1's daemon died")
                assert b.alive()
                print("OWN1 killed: OWN2 sent %d soundings and still follows bus state" % len(own2))
        finally:
            bus.stop()
    print("ok (%.1f s)" % (time.time() - t_start))
    return 0


if __name__ == "__main__":
    sys.exit(main())
