"""Issue 3: the daemon joins a configured UDP multicast group on a configured interface
(`--nmea-in udp://GROUP:PORT --nmea-in-interface ADDR`) and takes the sentences sent to the group,
plain and as IEC 61162-450 datagrams; datagrams for another group on the same port stay out.

Runs on the loopback interface: `lo` has no MULTICAST flag here, but a membership on 127.0.0.1 and
a sender with IP_MULTICAST_IF 127.0.0.1 and IP_MULTICAST_LOOP deliver locally all the same. The
join itself is checked in /proc/net/igmp (the kernel's memberships per device): on lo, and not on
the interface the kernel would have picked (the default route's).
"""

import json
import os
import random
import socket
import subprocess
import tempfile
import time
import unittest
import urllib.request

import echotwin_harness as h


def group_hex(group):
    """/proc/net/igmp prints a group as the in-memory u32 of its network-order bytes, in hex."""
    b = socket.inet_aton(group)
    return "%02X%02X%02X%02X" % (b[3], b[2], b[1], b[0])


def igmp_memberships():
    """{(device, group_hex)} from /proc/net/igmp."""
    out = set()
    device = None
    with open("/proc/net/igmp") as f:
        next(f)
        for line in f:
            if not line.startswith("\t"):
                device = line.split()[1]
            else:
                out.add((device, line.split()[0].upper()))
    return out


def sender():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
    return s


def wait(predicate, timeout=10.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


class MulticastInput(unittest.TestCase):
    def setUp(self):
        # A group of its own per run (administratively scoped 239.255/16), so tests running in
        # parallel, or other programs on the host, never share it.
        rnd = random.Random()
        self.group = "239.255.%d.%d" % (rnd.randint(1, 254), rnd.randint(1, 254))
        self.other = "239.255.%d.%d" % (rnd.randint(1, 254), rnd.randint(1, 254))
        while self.other == self.group:
            self.other = "239.255.%d.%d" % (rnd.randint(1, 254), rnd.randint(1, 254))
        self.port = h.free_port(socket.SOCK_DGRAM)

    def test_joins_on_the_configured_interface_and_accepts_the_group(self):
        with h.Daemon("--nmea-in", "udp://%s:%d" % (self.group, self.port), "--nmea-in-interface", "127.0.0.1") as dmn:
            members = igmp_memberships()
            self.assertIn(("lo", group_hex(self.group)), members)
            self.assertEqual([d for d, g in members if g == group_hex(self.group)], ["lo"])

            tx = sender()
            tx.sendto((h.gga(50.105, -10.095) + h.hdt(123.4)).encode(), (self.group, self.port))
            s = dmn.wait_for(lambda s: s["input"]["accepted"] >= 2, what="GGA and HDT from the group")
            self.assertAlmostEqual(s["lat_deg"], 50.105, delta=1e-6)
            self.assertAlmostEqual(s["lon_deg"], -10.095, delta=1e-6)
            self.assertAlmostEqual(s["heading_deg"], 123.4, delta=1e-6)

            # An IEC 61162-450 datagram on the same group: header, TAG block, sentence (roll: a
            # quantity no other source holds, so the estimator takes it from this one).
            body = "\\s:VR0001,n:1*%02X\\" % h.nmea_checksum("s:VR0001,n:1")
            tx.sendto(b"UdPbC\x00" + (body + h.sentence("YXXDR,A,2.5,D,ROLL")).encode(), (self.group, self.port))
            s = dmn.wait_for(lambda s: s["roll_deg"] is not None, what="XDR in a -450 datagram")
            self.assertAlmostEqual(s["roll_deg"], 2.5, delta=1e-6)
            self.assertEqual(dmn.metrics()["echotwin_input_iec450_datagrams_total"], 1)
            datagrams = dmn.metrics()["echotwin_input_datagrams_total"]
            self.assertEqual(datagrams, 2)

            # Another group on the same port: delivered on this host (a listener of our own proves
            # it), yet not to the daemon, whose socket is bound to its group.
            rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            rx.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            rx.bind((self.other, self.port))
            rx.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                          socket.inet_aton(self.other) + socket.inet_aton("127.0.0.1"))
            rx.settimeout(5)
            tx.sendto(h.hdt(10.0).encode(), (self.other, self.port))
            self.assertEqual(rx.recvfrom(200)[0], h.hdt(10.0).encode())
            # And a unicast datagram to the port on 127.0.0.1.
            u = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            u.sendto(h.hdt(20.0).encode(), ("127.0.0.1", self.port))
            # Then one more to the group: once it is counted, the two before it would have been too.
            tx.sendto(h.hdt(30.0).encode(), (self.group, self.port))
            self.assertTrue(wait(lambda: dmn.metrics()["echotwin_input_datagrams_total"] >= 3))
            time.sleep(0.2)
            self.assertEqual(dmn.metrics()["echotwin_input_datagrams_total"], 3)
            self.assertAlmostEqual(dmn.state()["heading_deg"], 30.0, delta=1e-6)
            for s_ in (tx, rx, u):
                s_.close()

        # Stopped: the membership is given back.
        self.assertTrue(wait(lambda: ("lo", group_hex(self.group)) not in igmp_memberships(), 5.0))

    def test_config_file_keys(self):
        # The same through the daemon config: "nmea_in" a group, "nmea_in_interface" 127.0.0.1.
        http = h.free_port()
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "daemon.json")
            with open(cfg, "w") as f:
                json.dump({"schema": "echotwin.daemon/1", "http": "127.0.0.1:%d" % http,
                           "ships": [{"id": "mc", "nmea_in": "udp://%s:%d" % (self.group, self.port),
                                      "nmea_in_interface": "127.0.0.1", "nmea_out": [], "echogram_out": []}]}, f)
            p = subprocess.Popen([os.path.join(h.BIN, "echotwind"), "--config", cfg, "--log-level", "warn"],
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
            state = lambda: json.loads(urllib.request.urlopen("http://127.0.0.1:%d/api/state" % http, timeout=5).read())
            try:
                def up():
                    try:
                        return state() is not None
                    except OSError:
                        return False
                self.assertTrue(wait(up, 20), "echotwind did not come up")
                self.assertEqual([d for d, g in igmp_memberships() if g == group_hex(self.group)], ["lo"])
                tx = sender()
                tx.sendto(h.hdt(45.5).encode(), (self.group, self.port))
                self.assertTrue(wait(lambda: state()["heading_deg"] is not None))
                self.assertAlmostEqual(state()["heading_deg"], 45.5, delta=1e-6)
                tx.close()
                self.assertIsNone(p.poll())
            finally:
                p.terminate()
                p.wait(10)


if __name__ == "__main__":
    unittest.main()
