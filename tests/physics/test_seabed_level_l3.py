"""Every catalogue sediment's bottom echo at L3 (the coherent sum of scatterers fixed on the seabed),
through `echotwin render`: the mean over 200 independent pings per sediment follows the Jackson
beam integral within the bound derived in seabed_integral.check_statistical_level. The scene sums
2000 scatterers per ping instead of 20 000 (`phenomena.coherent.scatterers_per_ping`) to keep the
file cheap: each stands for its share of the footprint's area, so the expected echo is the same for
any count, and the bound (relative standard deviation <= 1 per ping) holds for any count."""

import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import seabed_integral as si  # noqa: E402


class SeabedLevelL3(unittest.TestCase):
    def test_every_sediment(self):
        si.require_binaries("echotwin")
        si.check_statistical_level(self, "L3", {"coherent": {"scatterers_per_ping": 2000}})


if __name__ == "__main__":
    unittest.main()
