"""Plausibility limits per source (issue 18 item 5, docs/scene.md "Plausibility"): a source rule's
own `plausibility` keys override the scene-wide ones for that source's sentences only.

The scene holds every speed to 102 kn (the default) and lets every motion sensor roll to 90 deg,
but holds the GNSS of TAG s:GP0001 to 20 kn and the motion sensor of talker "YX" to 30 deg of roll.
Through the daemon's UDP input:

- SOG 25 kn from GP0001 is refused as implausible (its own limit), and /api/state keeps no SOG;
- the same 25 kn from GP0002 (no rule: the scene-wide 102 kn) is taken;
- XDR roll 40 deg from talker YX is refused, the same roll from talker AP is taken;
- each refusal is counted under echotwin_input_rejected_total{reason="implausible"}.

A bad key in a rule's plausibility, and a value outside its bounds, stop the daemon at start with
exit code 2 and an error naming the file, the JSON pointer of the key and the reason.
"""

import json
import os
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
from test_nmea_input_kinds import tagged  # noqa: E402

GP1_MAX_KN = 20.0
YX_MAX_ROLL_DEG = 30.0


def scene(sources):
    return {"schema": "echotwin.scene/1", "name": "per-source limits",
            "inputs": {"plausibility": {"max_speed_kn": 102}, "sources": sources}}


def implausible(d):
    return d.metrics()['echotwin_input_rejected_total{reason="implausible"}']


def vtg(sog_kn):
    return "GPVTG,90.0,T,,M,%.1f,N,%.1f,K,A" % (sog_kn, sog_kn * 1.852)


def start_fails(tmp, name, sources):
    path = os.path.join(tmp, name)
    with open(path, "w") as f:
        json.dump(scene(sources), f)
    args = [os.path.join(h.BIN, "echotwind"), "--scene", path,
            "--nmea-in", "udp://127.0.0.1:%d" % h.free_port(socket.SOCK_DGRAM), "--nmea-out", "tcp://127.0.0.1:0",
            "--echogram-out", "tcp://127.0.0.1:0", "--http", "127.0.0.1:%d" % h.free_port()]
    try:
        r = subprocess.run(args, capture_output=True, text=True, timeout=10)
    except subprocess.TimeoutExpired:
        raise AssertionError("%s: the daemon started with a bad per-source plausibility" % name)
    return r.returncode, r.stdout + r.stderr, path


def main():
    lat, lon = h.to_geo(700, 500)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "scene.json")
        with open(path, "w") as f:
            json.dump(scene([
                {"tag_source": "GP0001", "plausibility": {"max_speed_kn": GP1_MAX_KN}},
                {"talker": "YX", "plausibility": {"max_roll_deg": YX_MAX_ROLL_DEG}},
            ]), f)
        with h.Daemon(scene=path) as d:
            d.send(h.gga(lat, lon, time.strftime("%H%M%S.00", time.gmtime())) + h.hdt(90.0))
            d.wait_for(lambda s: s["lat_deg"] is not None, what="a position")
            assert implausible(d) == 0
            now = time.time()

            # 25 kn: within the scene's 102 kn, beyond GP0001's own 20 kn.
            d.send(tagged("GP0001", vtg(25.0), now))
            s = d.wait_for(lambda s: s["input"]["rejected"]["implausible"] == 1, timeout=5,
                           what="GP0001's 25 kn refused by its own limit")
            assert s["sog_kn"] is None, s["sog_kn"]
            assert implausible(d) == 1
            d.send(tagged("GP0001", vtg(GP1_MAX_KN - 1), now + 0.5))
            d.wait_for(lambda s: s["sog_kn"] is not None and abs(s["sog_kn"] - (GP1_MAX_KN - 1)) < 0.05, timeout=5,
                       what="GP0001's 19 kn (within its limit) taken")
            # The same 25 kn from a source with no rule: the scene-wide limit, taken.
            d.send(tagged("GP0002", vtg(25.0), now + 1.0))
            d.wait_for(lambda s: s["input"]["accepted_by_kind"].get("VTG", 0) >= 2 and s["sog_kn"] is not None, timeout=5,
                       what="GP0002's VTG taken")
            assert implausible(d) == 1, implausible(d)

            # Roll 40 deg: refused from talker YX (30 deg), taken from talker AP (scene's 90 deg).
            d.send(h.sentence("YXXDR,A,40.0,D,ROLL,A,0.0,D,PTCH"))
            d.wait_for(lambda s: s["input"]["rejected"]["implausible"] == 2, timeout=5,
                       what="YX's roll of 40 deg refused")
            assert d.state()["roll_deg"] in (None, 0.0), d.state()["roll_deg"]
            d.send(h.sentence("APXDR,A,40.0,D,ROLL,A,0.0,D,PTCH"))
            d.wait_for(lambda s: s["roll_deg"] == 40.0, timeout=5, what="AP's roll of 40 deg taken")
            assert implausible(d) == 2, implausible(d)
            print("per-source limits: GP0001 25 kn and YX roll 40 deg refused, GP0002 and AP taken; %d implausible"
                  % implausible(d))

        # A bad key, a value out of bounds: a clear error at start, naming file, key and reason.
        rc, log, p = start_fails(tmp, "bad_key.json", [{"talker": "YX", "plausibility": {"max_rol_deg": 30}}])
        assert rc == 2, (rc, log)
        assert p in log and "/inputs/sources/0/plausibility/max_rol_deg" in log and "unknown" in log.lower(), log
        rc, log, p = start_fails(tmp, "bad_value.json", [{"talker": "YX", "plausibility": {"max_roll_deg": 500}}])
        assert rc == 2, (rc, log)
        assert p in log and "/inputs/sources/0/plausibility/max_roll_deg" in log and "180" in log, log
        print("bad per-source plausibility keys refused at start, naming file and key")
    print("test_nmea_plausibility_per_source: ok")


if __name__ == "__main__":
    main()
