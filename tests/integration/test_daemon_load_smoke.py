"""bench/daemon_load in miniature (2 ships x 3 NMEA + 1 echogram client, 2 consoles, a 3 s window),
so the load program keeps working against the daemon it measures: every client connects and stays
connected, NMEA clients and gpsd watchers get depth batches, echogram clients and consoles get
pings, /metrics?ship= of every ship is read. Figures are not checked (docs/performance.md has them);
gpsd side by side only when Debian's gpsd is installed."""

import os
import re
import shutil
import subprocess
import unittest

import echotwin_harness as h


class DaemonLoadSmoke(unittest.TestCase):
    def test_small_run(self):
        args = [os.path.join(h.BIN, "daemon_load"), "--ships", "2", "--nmea-clients", "3", "--echogram-clients", "1",
                "--ws-consoles", "2", "--duration-s", "3", "--warmup-s", "2", "--echotwind", os.path.join(h.BIN, "echotwind")]
        gpsd = shutil.which("gpsd") or (os.path.exists("/usr/sbin/gpsd") and "/usr/sbin/gpsd")
        if gpsd:
            args += ["--gpsd", gpsd, "--gpsd-clients-per-instance", "2"]
        else:
            args.append("--no-gpsd")
        p = subprocess.run(args, capture_output=True, text=True, timeout=120)
        out = p.stdout
        self.assertEqual(p.returncode, 0, out + p.stderr)
        self.assertIn("connected: 10 of 10 daemon clients", out)
        self.assertIn("nmea: 6 clients open of 6", out)
        self.assertIn("echogram: 2 clients open of 2", out)
        self.assertIn("console: 2 open of 2", out)
        self.assertIn("refused connections 0", out)
        dpt_min = int(re.search(r"nmea: .* DPT per client in window min (\d+)", out).group(1))
        self.assertGreaterEqual(dpt_min, 1, out)
        self.assertIn("bad checksums 0", out)
        pings = int(re.search(r"echogram: .*\((\d+) samples\)", out).group(1))
        self.assertGreater(pings, 0, out)
        consoles = int(re.search(r"console: .*\((\d+) samples\)", out).group(1))
        self.assertGreater(consoles, 0, out)
        if gpsd:
            # 3 watchers per ship at 2 per instance: 2 instances per ship.
            self.assertIn("gpsd: 4 instances, 6 of 6 watchers open", out)
            gmin = int(re.search(r"gpsd: DPT per watcher in window min (\d+)", out).group(1))
            self.assertGreaterEqual(gmin, 1, out)
            self.assertIn("ratio: daemon cpu / gpsd cpu", out)


if __name__ == "__main__":
    unittest.main()
