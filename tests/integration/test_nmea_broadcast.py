"""UDP broadcast NMEA output (issue 17): `echotwind --nmea-out udp://127.255.255.255:PORT`, the
loopback network's broadcast address, read back by a client bound to 0.0.0.0:PORT as OpenCPN's
"UDP input on 10110" is. Linux refuses a send to a broadcast address without SO_BROADCAST
(EACCES), so without it nothing arrives and echotwin_nmea_udp_errors_total grows."""

import os
import socket
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

BROADCAST = "127.255.255.255"


def kernel_delivers_loopback_broadcast():
    """Whether this kernel delivers a datagram sent to 127.255.255.255 to 0.0.0.0:port."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as r, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        r.bind(("0.0.0.0", 0))
        r.settimeout(1.0)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        try:
            s.sendto(b"probe", (BROADCAST, r.getsockname()[1]))
            return r.recv(16) == b"probe"
        except OSError:
            return False


class Broadcast(unittest.TestCase):
    def test_broadcast_output_is_read_back(self):
        port = h.free_port(socket.SOCK_DGRAM)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
            rx.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            rx.bind(("0.0.0.0", port))
            rx.settimeout(5.0)
            with h.Daemon("--nmea-out", "udp://%s:%d" % (BROADCAST, port)) as d:
                lat, lon = 50.1, -10.1
                deadline = time.time() + 10
                got = b""
                while time.time() < deadline and b"DPT," not in got:
                    d.send(h.gga(lat, lon, time.strftime("%H%M%S.00", time.gmtime())))
                    try:
                        got += rx.recv(65536)
                    except socket.timeout:
                        pass
                m = d.metrics()
            self.assertIn(b"DPT,", got, "no DPT from the broadcast output; metrics %s" %
                          {k: v for k, v in m.items() if "udp" in k})
            for line in got.decode("ascii").split("\r\n"):
                if line:
                    self.assertTrue(h.checksum_ok(line), line)
            self.assertGreater(m["echotwin_nmea_udp_datagrams_sent_total"], 0)
            self.assertEqual(m["echotwin_nmea_udp_errors_total"], 0)


if __name__ == "__main__":
    if not kernel_delivers_loopback_broadcast():
        print("skipped: this kernel does not deliver a datagram sent to %s to a socket on 0.0.0.0 "
              "(no broadcast route on lo), so a broadcast output cannot be read back here" % BROADCAST)
        sys.exit(77)
    unittest.main()
