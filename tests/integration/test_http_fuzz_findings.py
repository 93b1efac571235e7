"""What the HTTP fuzz target (tests/fuzz/http_request_fuzz.cpp, scripts/fuzz) found, replayed
against the real daemon over a socket, so a fix stays fixed:

- a ship selector that is not UTF-8 (`GET /api/state?ship=1%F2x` sent as raw bytes, and the same
  on a /ws upgrade) was quoted in the JSON error and nlohmann's dump() threw: std::terminate, the
  daemon gone for one unauthenticated request. Now: 404 naming no ship, and the daemon serves on.
"""

import os
import socket
import sys

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

REQUESTS = [
    b"GET /api/state?ship=1\xf2x HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n",
    b"GET /ws?ship=1\xf2token=abc HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
    b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n",
]


def ask(port, raw):
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(raw)
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
        return data


def main():
    with h.Daemon() as d:
        for raw in REQUESTS:
            answer = ask(d.http_port, raw)
            status = answer.split(b"\r\n", 1)[0]
            assert status.startswith(b"HTTP/1.1 4"), (raw[:40], answer[:200])
            assert d.alive(), "the daemon died on %r: %s" % (raw[:40], d.log.decode(errors="replace")[-500:])
            assert d.state()["sounding"] is not None
            print("%r -> %s" % (raw[:32], status.decode()))
    print("test_http_fuzz_findings: ok")


if __name__ == "__main__":
    main()
