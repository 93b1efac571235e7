"""The receiver's noise bandwidth through `echotwin render --samples` (docs/model.md "Receiver"): the
displayed noise follows 10 log B, with B the receiver's filter (`phenomena.receiver_bandwidth_hz`, or
1 / tau when it is 0: a receiver matched to the pulse) in cascade with the transducer's own band f / Q
(`phenomena.transducer_q`), combined as Gaussian band-passes are: 1 / B^2 = 1 / B_rx^2 + 1 / B_tr^2.

50 kHz on the 50 m scale (its 0.3 ms pulse: 1 / tau = 3333 Hz), L1 (the mean noise, no random
draw), the seabed at 42.5 m below the transducer; the noise is compared over 5-35 m, above the echo.
  default (B_rx = 1/tau, Q = 15: B_tr = 3333 Hz)   B = 2357 Hz
  receiver_bandwidth_hz 10 000                    B = 3162 Hz   +1.28 dB
  transducer_q 5 (B_tr = 10 kHz)                  B = 3162 Hz   +1.28 dB (the same band, the other way)
  receiver_bandwidth_hz 1000                      B = 958 Hz    -3.91 dB
Every sample of the band moves by the same amount: the noise is the only contribution there, and
the TVG and the noise's spectrum level are the same in all four. Tolerance: the print rounding of
two samples, 0.01 dB; 0.011 taken.
"""

import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import echo_render as er  # noqa: E402

F_HZ, TAU_S = 50000.0, 0.3e-3


def bandwidth_hz(b_rx=0.0, q=15.0):
    b_rx = b_rx if b_rx > 0 else 1.0 / TAU_S
    b_tr = F_HZ / q
    return 1.0 / math.sqrt(1.0 / b_rx ** 2 + 1.0 / b_tr ** 2)


class NoiseBandwidth(unittest.TestCase):
    def noise(self, tmp, tag, phenomena):
        sc = er.flat_scene(45.0, "medium-sand", fidelity="L1", phenomena=phenomena, frequency_hz=50000, range_m=50)
        start, step, pings = er.render_samples(tmp, tag, sc, 2)
        return [v for k, v in enumerate(pings[-1]) if 5.0 <= start + k * step <= 35.0]

    def test_noise_follows_the_receiver_and_transducer_band(self):
        er.require_binary()
        tmp = tempfile.mkdtemp(prefix="echotwin-noise-bandwidth-")
        base = self.noise(tmp, "default", {})
        b0 = bandwidth_hz()
        self.assertAlmostEqual(b0, 2357.0, delta=1.0)
        for tag, ph, b in (("rx10k", {"receiver_bandwidth_hz": 10000}, bandwidth_hz(b_rx=10000)),
                           ("q5", {"transducer_q": 5}, bandwidth_hz(q=5)),
                           ("rx1k", {"receiver_bandwidth_hz": 1000}, bandwidth_hz(b_rx=1000))):
            got = self.noise(tmp, tag, ph)
            want = 10 * math.log10(b / b0)
            self.assertEqual(len(got), len(base))
            for k, (a, g) in enumerate(zip(base, got)):
                self.assertAlmostEqual(g - a, want, delta=0.011, msg=(tag, k))


if __name__ == "__main__":
    unittest.main()
