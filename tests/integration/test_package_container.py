"""The container's configuration, run outside a container (this machine has no Docker engine):
docker/Dockerfile's ENTRYPOINT + CMD started as they stand, with only the port numbers changed to
free ones, and the control token handed over as docker/compose.yaml does (the environment) or as a
secret file. The daemon is then reached on a non-loopback address of this host, as a client
outside the container would reach it: HTTP, the echogram and the UDP input answer; control is
refused without the token and applied with it. The image's HEALTHCHECK script passes on the live
daemon and fails once it is gone. Every port the command line opens is EXPOSEd and published by
compose; .dockerignore keeps build/ and node_modules/ out of the build context. A bad token in the
environment stops the daemon with a message naming the variable.
"""

import json
import os
import re
import secrets
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

import yaml

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

ROOT = os.path.join(h.TESTS, "..")
DOCKER = os.path.join(ROOT, "docker")


def dockerfile_runtime():
    """ENTRYPOINT, CMD, EXPOSE and HEALTHCHECK of the Dockerfile's last stage."""
    with open(os.path.join(DOCKER, "Dockerfile")) as f:
        text = f.read().replace("\\\n", " ")
    stage = text[text.rindex("\nFROM "):]
    out = {"EXPOSE": []}
    for line in stage.splitlines():
        word, _, rest = line.strip().partition(" ")
        if word in ("ENTRYPOINT", "CMD"):
            out[word] = json.loads(rest)
        elif word == "EXPOSE":
            out["EXPOSE"] += rest.split()
        elif word == "HEALTHCHECK":
            out["HEALTHCHECK"] = json.loads(rest[rest.index("CMD") + 3:])
        elif word == "COPY" and "healthcheck" in rest:
            src, dst = rest.split()[-2:]
            out["healthcheck_copy"] = (src, dst)
    return out


def local_address():
    """This host's address on its default route (no packet is sent), else loopback."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("192.0.2.1", 9))  # TEST-NET-1 (RFC 5737)
            return s.getsockname()[0]
        except OSError:
            return "127.0.0.1"


def request(method, url, body=None, token=None):
    req = urllib.request.Request(url, data=body, method=method)
    if token:
        req.add_header("Authorization", "Bearer " + token)
    if body is not None:
        req.add_header("Content-Type", "application/json")
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode()


class Container:
    """The image's command line on this host, ports renumbered."""

    def __init__(self, cfg, env):
        self.ports = {}
        args = []
        for a in cfg["ENTRYPOINT"][1:] + cfg["CMD"]:
            m = re.match(r"^((?:udp|tcp)://)?0\.0\.0\.0:(\d+)$", a)
            if m:
                kind = socket.SOCK_DGRAM if m.group(1) == "udp://" else socket.SOCK_STREAM
                key = ((m.group(1) or "tcp://")[:3], int(m.group(2)))
                self.ports[key] = h.free_port(kind)
                a = "%s0.0.0.0:%d" % (m.group(1) or "", self.ports[key])
            args.append(a)
        assert cfg["ENTRYPOINT"][0] == "echotwind", cfg["ENTRYPOINT"]
        self.args = [os.path.join(h.BIN, "echotwind")] + args + ["--log-level", "warn"]
        self.env = dict(os.environ, **env)

    def __enter__(self):
        self.proc = subprocess.Popen(self.args, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        deadline = time.time() + 20
        while True:
            try:
                request("GET", "http://127.0.0.1:%d/api/state" % self.ports[("tcp", 8080)])
                return self
            except OSError:
                assert self.proc.poll() is None, self.proc.stdout.read().decode(errors="replace")
                assert time.time() < deadline, "the image's command line did not come up"
                time.sleep(0.05)

    def __exit__(self, *exc):
        if self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(10)


def main():
    cfg = dockerfile_runtime()
    # Every socket the command line opens is EXPOSEd, and the image's HTTP port is 8080.
    opened = set()
    for a in cfg["CMD"]:
        m = re.match(r"^((?:udp|tcp)://)?0\.0\.0\.0:(\d+)$", a)
        if m:
            opened.add("%s/%s" % (m.group(2), (m.group(1) or "tcp://")[:3]))
    assert opened == {"10110/udp", "10110/tcp", "10111/tcp", "8080/tcp"}, opened
    assert opened <= set(cfg["EXPOSE"]), (opened, cfg["EXPOSE"])
    assert cfg["HEALTHCHECK"] == [os.path.basename(cfg["healthcheck_copy"][1])] or \
        cfg["HEALTHCHECK"] == [cfg["healthcheck_copy"][1]], cfg
    health = os.path.join(ROOT, cfg["healthcheck_copy"][0])

    with open(os.path.join(DOCKER, "compose.yaml")) as f:
        compose = yaml.safe_load(f)
    svc = compose["services"]["echotwind"]
    published = {p.rsplit(":", 1)[1] if "/" in p else p.rsplit(":", 1)[1] + "/tcp" for p in svc["ports"]}
    assert opened <= published, (opened, published)
    assert "ECHOTWIN_CONTROL_TOKEN" in svc["environment"], svc
    with open(os.path.join(ROOT, ".dockerignore")) as f:
        ignored = f.read().split()
    for must in ("build/", "**/node_modules/", ".git"):
        assert must in ignored, (must, ignored)

    addr = local_address()
    print("reaching the daemon at", addr)
    token = secrets.token_hex(12)
    with tempfile.TemporaryDirectory() as tmp:
        token_file = os.path.join(tmp, "control_token")
        with open(token_file, "w") as f:
            f.write(token + "\n")  # as `echo "$token" > file` writes it
        for how, env in (("environment", {"ECHOTWIN_CONTROL_TOKEN": token}),
                         ("secret file", {"ECHOTWIN_CONTROL_TOKEN_FILE": token_file})):
            with Container(cfg, env) as c:
                http = "http://%s:%d" % (addr, c.ports[("tcp", 8080)])
                status, _ = request("GET", http + "/api/state")
                assert status == 200, status
                # UDP input from outside.
                tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                lat, lon = h.to_geo(0.0, 0.0)
                deadline = time.time() + 10
                while json.loads(request("GET", http + "/api/state")[1])["lat_deg"] is None:
                    tx.sendto((h.gga(lat, lon) + h.hdt(90.0)).encode(), (addr, c.ports[("udp", 10110)]))
                    assert time.time() < deadline, "UDP input not taken"
                    time.sleep(0.1)
                tx.close()
                # The echogram port answers with Ping-protocol frames.
                with socket.create_connection((addr, c.ports[("tcp", 10111)]), timeout=10) as e:
                    head = b""
                    while len(head) < 2:
                        chunk = e.recv(64)
                        assert chunk, "echogram port closed"
                        head += chunk
                    assert head[:2] == b"BR", head
                # Control: refused without the token, applied with it.
                gain = json.loads(request("GET", http + "/api/settings")[1])["gain"]
                want = 3 if gain != 3 else 4
                body = json.dumps({"gain": want}).encode()
                status, text = request("PUT", http + "/api/settings", body)
                assert status == 403, (status, text)
                assert json.loads(request("GET", http + "/api/settings")[1])["gain"] == gain
                status, text = request("PUT", http + "/api/settings", body, token="x" + token)
                assert status == 403, (how, status, text)
                status, text = request("PUT", http + "/api/settings", body, token=token)
                assert status == 200, (how, status, text)
                assert json.loads(request("GET", http + "/api/settings")[1])["gain"] == want
                # The HEALTHCHECK: passes now, fails once the daemon is gone.
                henv = dict(os.environ, ECHOTWIN_HEALTH_PORT=str(c.ports[("tcp", 8080)]))
                r = subprocess.run([health], env=henv, capture_output=True, text=True, timeout=10)
                assert r.returncode == 0, r.stdout + r.stderr
                c.proc.terminate()
                c.proc.wait(10)
                r = subprocess.run([health], env=henv, capture_output=True, text=True, timeout=10)
                assert r.returncode != 0, "health check passed with no daemon"
            print("token by %s: view without, control with; health check follows the daemon" % how)

        # A bad token stops the daemon before it listens, naming where the token came from.
        for env, names in (({"ECHOTWIN_CONTROL_TOKEN": "short"}, "ECHOTWIN_CONTROL_TOKEN"),
                           ({"ECHOTWIN_CONTROL_TOKEN": token, "ECHOTWIN_CONTROL_TOKEN_FILE": token_file},
                            "ECHOTWIN_CONTROL_TOKEN"),
                           ({"ECHOTWIN_CONTROL_TOKEN_FILE": os.path.join(tmp, "missing")}, "missing")):
            c = Container(cfg, env)
            r = subprocess.run(c.args, env=c.env, capture_output=True, text=True, timeout=20)
            assert r.returncode == 2, (env, r.returncode, r.stdout, r.stderr)
            assert names in r.stdout + r.stderr, (env, r.stdout + r.stderr)


if __name__ == "__main__":
    main()
