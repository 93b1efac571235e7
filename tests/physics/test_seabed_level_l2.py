"""Every catalogue sediment's bottom echo at L2 (Rayleigh speckle on), through `echotwin render`:
the mean over 200 independent pings per sediment follows the Jackson beam integral within the bound
derived in seabed_integral.check_statistical_level (4 / sqrt(N) relative, plus L1's 0.15 dB)."""

import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import seabed_integral as si  # noqa: E402


class SeabedLevelL2(unittest.TestCase):
    def test_every_sediment(self):
        si.require_binaries("echotwin")
        si.check_statistical_level(self, "L2", {"speckle": {}})


if __name__ == "__main__":
    unittest.main()
