"""Many ships on the console's endpoints (docs/operations.md "Many ships"): a two-ship daemon (OWN1,
the embedded scene; OWN2, the same scene renamed with a 3.0 m transducer draft), each fed on its own
UDP input. /ws?ship=, /api/settings?ship= (GET and PUT) and /api/scene?ship= reach the named ship
(index or id), ship 0 without it; a settings change on one ship leaves the other alone and reaches
only its own consoles; an unknown ship is a 404 naming it; the control rule (loopback open,
elsewhere the token) holds per ship; /api/ships lists the ships for the console's selector.
"""

import json
import os
import socket
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
from echotwin_harness import DEFAULT_DRAFT_M, TESTS, Daemon, builtin_depth_m, free_port, gga, hdt, to_geo  # noqa: E402
from test_console_ws import Ws, decode_ping, http  # noqa: E402

OWN2_DRAFT_M = 3.0
TOKEN = "ship-select-token-for-tests"


def write_config(tmp, own2_udp):
    with open(os.path.join(TESTS, "..", "scenes", "default.json")) as f:
        scene = json.load(f)
    scene["name"] = "Second ship bay"
    scene["transducer"]["draft_m"] = OWN2_DRAFT_M
    scene_path = os.path.join(tmp, "own2.json")
    with open(scene_path, "w") as f:
        json.dump(scene, f)
    cfg = os.path.join(tmp, "fleet.json")
    with open(cfg, "w") as f:
        # Ship 0's inputs, outputs and HTTP come from the harness's flags.
        json.dump({"schema": "echotwin.daemon/1", "control_token": TOKEN,
                   "ships": [{"id": "OWN1"},
                             {"id": "OWN2", "scene": "own2.json", "nmea_in": "udp://127.0.0.1:%d" % own2_udp,
                              "nmea_out": [], "echogram_out": []}]}, f)
    return cfg


def drain(ws, seconds):
    """Every message for `seconds`: (text messages as dicts, binary frames decoded)."""
    texts, frames = [], []
    end = time.time() + seconds
    ws.s.settimeout(0.2)
    try:
        while time.time() < end:
            try:
                op, p = ws.recv()
            except socket.timeout:
                continue
            if op == 1:
                texts.append(json.loads(p))
            elif op == 2:
                frames.append(decode_ping(p))
            elif op == 8:
                raise ConnectionError("closed by the daemon")
    finally:
        ws.s.settimeout(5.0)
    return texts, frames


def settings(port, ship=None):
    st, body = http(port, "GET", "/api/settings" + ("" if ship is None else "?ship=" + ship))
    assert st == 200, (st, body)
    return json.loads(body)


def device(port, ship=None):
    """The settings without the alarms, which change with the input (OWN1 has none: input lost)."""
    s = settings(port, ship)
    del s["alarms"]
    return s


def main():
    own2_udp = free_port(socket.SOCK_DGRAM)
    remote = free_port()
    with tempfile.TemporaryDirectory() as tmp, \
            Daemon("--config", write_config(tmp, own2_udp), "--http", "0.0.0.0:%d" % remote) as d:
        port = d.http_port
        tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        lat, lon = to_geo(-1200.0, 0.0)
        feed2 = lambda: tx.sendto((gga(lat, lon) + hdt(90.0)).encode(), ("127.0.0.1", own2_udp))

        st, body = http(port, "GET", "/api/ships")
        assert st == 200, (st, body)
        assert json.loads(body)["ships"] == [
            {"id": "OWN1", "index": 0, "scene": "Synthetic bay (embedded default)"},
            {"id": "OWN2", "index": 1, "scene": "Second ship bay"}], body

        # Each console greets with its own ship: hello, settings and scene.
        c0 = Ws(port)
        c1 = Ws(port, "/ws?ship=1")
        c1b = Ws(port, "/ws?ship=OWN2")
        for ws, ship_id, index, draft in ((c0, "OWN1", 0, DEFAULT_DRAFT_M), (c1, "OWN2", 1, OWN2_DRAFT_M),
                                          (c1b, "OWN2", 1, OWN2_DRAFT_M)):
            assert ws.status == 101, ws.status
            hello = ws.recv_json("hello")
            assert hello["ship"] == {"id": ship_id, "index": index} and hello["ships"] == 2, hello
            assert hello["scene"]["transducer"]["draft_m"] == draft, hello["scene"]
            assert ws.recv_json("settings")["settings"]["ship_id"] == ship_id
        for q, name in (("", "Synthetic bay (embedded default)"), ("?ship=0", "Synthetic bay (embedded default)"),
                        ("?ship=OWN1", "Synthetic bay (embedded default)"), ("?ship=1", "Second ship bay"),
                        ("?ship=OWN2", "Second ship bay")):
            st, body = http(port, "GET", "/api/scene" + q)
            assert st == 200 and json.loads(body)["name"] == name, (q, st, body)
        assert settings(port)["ship_id"] == "OWN1" and settings(port, "OWN1")["ship_id"] == "OWN1"
        assert settings(port, "1")["ship_id"] == "OWN2" and settings(port, "OWN2")["ship_id"] == "OWN2"

        # Frames and state: only OWN2 has a position; its console sees its pings (its draft, a
        # depth at the fed position), OWN1's console only OWN1's (its draft, no depth).
        expected = builtin_depth_m(lat, lon) - OWN2_DRAFT_M
        deadline = time.time() + 10
        p = None
        while time.time() < deadline:
            feed2()
            p = c1.recv_ping()
            assert abs(p["draft_m"] - OWN2_DRAFT_M) < 1e-6, p["draft_m"]
            if p["depth_m"] is not None and abs(p["depth_m"] - expected) < 0.6:
                break
        assert p and p["depth_m"] is not None and abs(p["depth_m"] - expected) < 0.6, (p and p["depth_m"], expected)
        state1 = c1.recv_json("state")["state"]
        assert abs(state1["lat_deg"] - lat) < 1e-6, state1
        feed2()
        texts0, frames0 = drain(c0, 1.5)
        assert frames0, "OWN1's console got no frames"
        assert all(abs(f["draft_m"] - DEFAULT_DRAFT_M) < 1e-6 and f["depth_m"] is None for f in frames0), \
            [(f["draft_m"], f["depth_m"]) for f in frames0]
        states0 = [m["state"] for m in texts0 if m["type"] == "state"]
        assert states0 and all(s["lat_deg"] is None for s in states0), states0

        # A change through OWN2's /ws: OWN2's consoles see it, OWN1's settings and console do not.
        before0 = device(port)
        s1 = settings(port, "1")
        new_range = next(r for r in s1["range_scales_m"] if r != s1["range_m"] and r != before0["range_m"])
        new_gain = (before0["gain"] + 3) % 10
        c1.send_json({"type": "set", "id": 5, "settings": {"range_m": new_range, "gain": new_gain, "palette": "ek500"}})
        r = c1.recv_json("result")
        assert r["ok"] and r["id"] == 5, r
        s1b = c1b.recv_json("settings")["settings"]
        assert s1b["ship_id"] == "OWN2" and s1b["range_m"] == new_range and s1b["gain"] == new_gain, s1b
        assert s1b["palette"] == "ek500", s1b
        after = settings(port, "OWN2")
        assert after["range_m"] == new_range and after["gain"] == new_gain, after
        texts0, frames0 = drain(c0, 1.0)
        assert not [m for m in texts0 if m["type"] == "settings"], texts0
        assert device(port) == before0, (device(port), before0)
        assert frames0 and all(f["range_m"] == before0["range_m"] for f in frames0), [f["range_m"] for f in frames0]
        deadline = time.time() + 5
        feed2()
        while c1.recv_ping()["range_m"] != new_range:
            assert time.time() < deadline, "OWN2's frames never showed the new range"

        # A change through PUT /api/settings?ship=1: the same, and a refused patch changes nothing.
        st, body = http(port, "PUT", "/api/settings?ship=1", json.dumps({"alarm_depth_m": 7.5}).encode())
        assert st == 200 and json.loads(body)["alarm_depth_m"] == 7.5 and json.loads(body)["ship_id"] == "OWN2", body
        assert c1b.recv_json("settings")["settings"]["alarm_depth_m"] == 7.5
        st, body = http(port, "PUT", "/api/settings?ship=OWN2", json.dumps({"gain": 12}).encode())
        assert st == 400 and "/gain" in json.loads(body)["error"], (st, body)
        assert settings(port, "1")["gain"] == new_gain
        texts0, _ = drain(c0, 0.5)
        assert not [m for m in texts0 if m["type"] == "settings"], texts0
        assert device(port) == before0, (device(port), before0)
        # And the other way round: ship 0 by id, OWN2 untouched.
        st, body = http(port, "PUT", "/api/settings?ship=OWN1", json.dumps({"alarm_depth_m": 4.5}).encode())
        assert st == 200 and json.loads(body)["ship_id"] == "OWN1", body
        assert c0.recv_json("settings")["settings"]["alarm_depth_m"] == 4.5
        assert settings(port, "1")["alarm_depth_m"] == 7.5

        # Unknown ships: 404 naming the ship on every endpoint, and nothing changes.
        for method, path in (("GET", "/api/settings?ship=zulu"), ("PUT", "/api/settings?ship=zulu"),
                             ("GET", "/api/scene?ship=zulu"), ("GET", "/api/state?ship=zulu")):
            st, body = http(port, method, path, b'{"gain": 1}' if method == "PUT" else None)
            assert st == 404 and "zulu" in json.loads(body)["error"], (path, st, body)
        for path in ("/ws?ship=2", "/ws?ship=zulu"):
            ws = Ws(port, path)
            assert ws.status == 404, (path, ws.status)
            ws.close()
        st, body = http(port, "GET", "/api/scene?ship=2")
        assert st == 404 and "'2'" in json.loads(body)["error"], body
        assert settings(port, "1")["gain"] == new_gain and settings(port)["gain"] == before0["gain"]

        # Off loopback, control needs the token on every ship; viewing does not.
        v1 = Ws(remote, "/ws?ship=OWN2")
        hello = v1.recv_json("hello")
        assert hello["control"] is False and hello["ship"]["id"] == "OWN2", hello
        v1.send_json({"type": "set", "id": 1, "settings": {"gain": 1}})
        r = v1.recv_json("result")
        assert not r["ok"] and "token" in r["error"], r
        st, _ = http(remote, "PUT", "/api/settings?ship=1", b'{"gain": 1}')
        assert st == 403
        assert settings(port, "1")["gain"] == new_gain
        k1 = Ws(remote, "/ws?ship=1&token=" + TOKEN)
        assert k1.recv_json("hello")["control"] is True
        st, body = http(remote, "PUT", "/api/settings?ship=1", b'{"gain": 1}', {"Authorization": "Bearer " + TOKEN})
        assert st == 200 and json.loads(body)["gain"] == 1, body
        assert settings(port)["gain"] == before0["gain"]

        for ws in (c0, c1, c1b, v1, k1):
            ws.close()
        tx.close()
        # The loopback server's consoles of both ships (the other server counts its own two).
        assert d.metrics()["echotwin_console_clients_total"] == 3
        assert d.alive()
    print("test_console_ship_select: ok")


if __name__ == "__main__":
    main()
