"""`--version` on both binaries (issue 17): the CMake project() version and the git revision read at
configure time ("unknown" outside a git checkout), exit 0."""

import os
import re
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402

ROOT = os.path.join(h.TESTS, "..")


class Version(unittest.TestCase):
    def test_both_binaries(self):
        with open(os.path.join(ROOT, "CMakeLists.txt")) as f:
            version = re.search(r"project\(echotwin VERSION (\S+)", f.read()).group(1)
        for name in ("echotwind", "echotwin"):
            p = subprocess.run([os.path.join(h.BIN, name), "--version"], capture_output=True, text=True, timeout=30)
            self.assertEqual(p.returncode, 0, p.stderr)
            m = re.fullmatch(r"%s (\S+) \(git (\S+)\)\n" % name, p.stdout)
            self.assertTrue(m, p.stdout)
            self.assertEqual(m.group(1), version)
            self.assertTrue(m.group(2) == "unknown" or re.fullmatch(r"[0-9a-f]{7,40}(-dirty)?", m.group(2)), m.group(2))


if __name__ == "__main__":
    unittest.main()
