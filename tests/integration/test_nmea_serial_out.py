"""NMEA output on a serial device (issue 17): `echotwind --nmea-out
serial://DEVICE?baud=38400&framing=8O2` on the slave side of a pseudo-terminal pair (os.openpty, the
kernel's own pty driver standing in for a USB RS-422 adapter); the test reads the master side. The
line's settings are read back from the slave with termios; a bad spec and a missing device are
refused at start with the reason and a non-zero exit."""

import os
import select
import subprocess
import sys
import termios
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

DAEMON = os.path.join(h.BIN, "echotwind")


class SerialOutput(unittest.TestCase):
    def test_pty_pair(self):
        master, slave = os.openpty()
        path = os.ttyname(slave)
        try:
            # The Linux pty driver refuses CS7 (EINVAL) and drops PARENB (it keeps PARODD and CSTOPB),
            # so on a pty the framing shows as 8 data bits, the odd-parity bit and two stop bits.
            with h.Daemon("--nmea-out", "serial://%s?baud=38400&framing=8O2" % path) as d:
                got = b""
                deadline = time.time() + 10
                while time.time() < deadline and got.count(b"DPT,") < 2:
                    d.send(h.gga(50.1, -10.1, time.strftime("%H%M%S.00", time.gmtime())))
                    r, _, _ = select.select([master], [], [], 0.3)
                    if r:
                        got += os.read(master, 4096)
                attrs = termios.tcgetattr(slave)
            self.assertGreaterEqual(got.count(b"DPT,"), 2, got[-300:])
            lines = [l for l in got.decode("ascii").split("\r\n") if l.startswith("$")]
            self.assertTrue(lines)
            for line in lines[1:-1]:  # the first and last may be cut by the reads
                self.assertTrue(h.checksum_ok(line), line)
            iflag, oflag, cflag, lflag, ispeed, ospeed, cc = attrs
            self.assertEqual((ispeed, ospeed), (termios.B38400, termios.B38400))
            self.assertEqual(cflag & termios.CSIZE, termios.CS8)
            self.assertTrue(cflag & termios.PARODD, "odd parity")
            self.assertTrue(cflag & termios.CSTOPB, "two stop bits")
            self.assertFalse(oflag & termios.OPOST, "raw output: CR LF unchanged")
        finally:
            os.close(master)
            os.close(slave)

    def test_refusals(self):
        for spec, why in (("serial:///dev/ttyUSB0?baud=1234", "baud must be one of"),
                          ("serial:///dev/ttyUSB0?framing=9N1", "framing must be"),
                          ("serial:///dev/ttyUSB0?speed=4800", "unknown parameter 'speed'"),
                          ("serial://ttyUSB0", "absolute path")):
            p = subprocess.run([DAEMON, "--nmea-out", spec, "--http", "127.0.0.1:0", "--nmea-in", "udp://127.0.0.1:0",
                                "--echogram-out", "tcp://127.0.0.1:0"], capture_output=True, text=True, timeout=30)
            self.assertNotEqual(p.returncode, 0, spec)
            self.assertIn(why, p.stderr + p.stdout, spec)
        p = subprocess.run([DAEMON, "--nmea-out", "serial:///nonexistent/ttyX", "--http", "127.0.0.1:0",
                            "--nmea-in", "udp://127.0.0.1:0", "--echogram-out", "tcp://127.0.0.1:0"],
                           capture_output=True, text=True, timeout=30)
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("/nonexistent/ttyX", p.stderr + p.stdout)


if __name__ == "__main__":
    unittest.main()
