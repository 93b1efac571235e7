"""Issue 2: scripts/demo brings the daemon and the feed up, the NMEA port shows checksummed
DPT/DBT with a depth, and Ctrl-C (SIGINT to the process group) stops everything."""

import os
import signal
import socket
import subprocess
import time
import unittest

import echotwin_harness as h

DEMO = os.path.join(h.TESTS, "..", "scripts", "demo")


class Demo(unittest.TestCase):
    def test_demo_serves_depth_and_stops_on_ctrl_c(self):
        port = h.free_port()
        http = h.free_port()
        env = dict(os.environ, ECHOTWIN_NMEA_IN_PORT=str(port), ECHOTWIN_NMEA_OUT_PORT=str(port),
                   ECHOTWIN_HTTP_PORT=str(http), ECHOTWIN_ECHOGRAM_PORT=str(h.free_port()))
        proc = subprocess.Popen([DEMO], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                start_new_session=True)
        try:
            deadline = time.time() + 240  # the demo may have to configure the build first
            sock = None
            while time.time() < deadline and sock is None:
                if proc.poll() is not None:
                    self.fail("demo exited early: %s" % proc.stdout.read().decode(errors="replace"))
                try:
                    sock = socket.create_connection(("127.0.0.1", port), timeout=5)
                except OSError:
                    time.sleep(0.2)
            self.assertIsNotNone(sock, "demo never listened")
            reader = sock.makefile("r", encoding="ascii", newline="\r\n")
            seen_depth = False
            for _ in range(20):
                line = h.read_until(reader, lambda l: l.startswith("$SD"), timeout=5)
                self.assertTrue(h.checksum_ok(line), line)
                if line.startswith("$SDDPT") and line.split(",")[1] != "":
                    seen_depth = True
                    break
            self.assertTrue(seen_depth, "no DPT with a depth from the demo's feed")
            reader.close()
            sock.close()

            os.killpg(proc.pid, signal.SIGINT)
            out, _ = proc.communicate(timeout=15)
            text = out.decode(errors="replace")
            self.assertIn("nc 127.0.0.1 %d" % port, text)
            self.assertIn("http://127.0.0.1:%d/" % http, text)  # the console's address (issue 17)
            self.assertIn("demo: stopped", text)
            self.assertIn("echotwind stopped", text)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        # Nothing is left listening on the demo's port.
        with self.assertRaises(OSError):
            socket.create_connection(("127.0.0.1", port), timeout=1).close()


if __name__ == "__main__":
    unittest.main()
