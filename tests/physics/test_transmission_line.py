"""The transmission (zero) line and ring-down at the top of the picture, through the product
(`echotwin render --samples`; core/echo/stages/transmission_line.cpp, docs/model.md "Transmission
line and ring-down").

A navigational sounder draws the transmit pulse as a band at 0 m below the transducer, and a range
shift moves it off the screen (Furuno, acoustics.md §2.3). During the pulse, device range 0 to
c tau / 2, the leakage is above the receiver's ceiling, so those samples sit at the ceiling; after
it the transducer (quality Q) rings down, its intensity falling by exp(-(x - c tau/2) / lambda)
with lambda = c Q / (4 pi f) (amplitude time constant Q / (pi f), acoustics.md §1.5). The samples
average the intensity over their cells, and the average of an exponential over two cells one step
apart differs by exactly exp(-step / lambda): 10 log10(e) step / lambda dB.
"""

import csv
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
import echo_render as er  # noqa: E402

C = 1500.0    # device and true sound speed in flat_scene
Q = 15.0      # phenomena.transducer_q default (core/echo/echo_config.hpp)
CEILING_DB = 20.0  # phenomena.receiver.ceiling_db default
LOG10E = 10.0 / math.log(10.0)


def scene(frequency_hz, range_m, line, shift_m=0.0):
    ph = {"transmission_line": {}} if line else {}
    s = er.flat_scene(32.5, "medium-sand", fidelity="L1", phenomena=ph, frequency_hz=frequency_hz, range_m=range_m)
    s["device"]["shift_m"] = shift_m
    return s


def render(tmp, tag, sc, pings=2):
    """One `echotwin render` run: (range_start_m, range_step_m, the last ping's samples, the
    detected depths per ping from its CSV)."""
    path = os.path.join(tmp, tag + ".json")
    with open(path, "w") as f:
        json.dump(sc, f)
    samples, out = os.path.join(tmp, tag + ".samples"), os.path.join(tmp, tag + ".csv")
    r = subprocess.run([er.EXE, "render", "--scene", path, "--pings", str(pings), "--fidelity", sc["fidelity"],
                        "--png", os.path.join(tmp, tag + ".png"), "--samples", samples, "--csv", out],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, "echotwin render failed: " + r.stderr
    with open(samples) as f:
        rows = [line.rstrip("\n").split(",") for line in f]
    with open(out) as f:
        depths = [row["detected_depth_below_transducer_m"] for row in csv.DictReader(f)]
    last = rows[-1]
    return float(last[1]), float(last[2]), [float(x) for x in last[3:]], depths


def check_ring_down(tmp, frequency_hz, range_m, pulse_s, failures):
    start, step, on, depths_on = render(tmp, "on%d" % frequency_hz, scene(frequency_hz, range_m, True))
    _, _, off, depths_off = render(tmp, "off%d" % frequency_hz, scene(frequency_hz, range_m, False))
    pulse_m = C * pulse_s / 2.0
    lam = C * Q / (4.0 * math.pi * frequency_hz)
    # Inside the pulse: at the ceiling (with the feature off: noise, far below it).
    inside = [k for k in range(len(on)) if start + (k + 0.5) * step <= pulse_m]
    if not inside or any(on[k] != CEILING_DB for k in inside):
        failures.append("%d Hz: samples inside the pulse %s are not at the ceiling: %s"
                        % (frequency_hz, inside, [on[k] for k in inside]))
    # The ring-down: consecutive cells wholly after the pulse, below the ceiling, and 30 dB over
    # the noise (the off run), so the noise moves a sample by < 10 log10(1.001) = 0.004 dB. Each
    # difference: exactly -10 log10(e) step / lambda, +- 0.01 dB of %.2f rounding (two samples)
    # and 0.01 dB of noise (both samples): tolerance 0.03 dB.
    expect = -LOG10E * step / lam
    diffs = []
    for k in range(len(on) - 1):
        a = start - 0.5 * step + k * step
        if a < pulse_m or on[k] >= CEILING_DB - 0.01:
            continue
        if on[k + 1] < off[k + 1] + 30.0:
            break
        diffs.append(on[k + 1] - on[k])
    if len(diffs) < 2:
        failures.append("%d Hz: no ring-down drawn after the pulse (samples %s, feature off %s)"
                        % (frequency_hz, on[:12], off[:12]))
    for d in diffs:
        if abs(d - expect) > 0.03:
            failures.append("%d Hz: ring-down step %.3f dB, expected %.3f dB (lambda = c Q / (4 pi f) = %.4f m)"
                            % (frequency_hz, d, expect, lam))
    # Not asserted here: the detected depth. Detection's blanking follows the pulse and this
    # ring-down (docs/model.md "Blanking"); tests/physics/test_detection_blanking.py checks depths
    # with the line on.
    print("%d Hz: %d samples at the ceiling, ring-down %s dB per sample (expected %.3f), depths %s"
          % (frequency_hz, len(inside), ["%.2f" % d for d in diffs], expect, depths_on))


def main():
    er.require_binary()
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        check_ring_down(tmp, 50000, 50, 0.3e-3, failures)   # 50 m scale: 0.3 ms, 5 cm samples
        check_ring_down(tmp, 200000, 10, 0.1e-3, failures)  # 10 m scale: 0.1 ms, 1 cm samples
        # A range shift of 5 m moves the band off the screen: the first samples are the same with
        # and without it.
        _, _, shifted_on, _ = render(tmp, "shift_on", scene(50000, 50, True, shift_m=5.0))
        _, _, shifted_off, _ = render(tmp, "shift_off", scene(50000, 50, False, shift_m=5.0))
        if shifted_on[:20] != shifted_off[:20]:
            failures.append("a 5 m range shift still shows the transmission line: %s vs %s"
                            % (shifted_on[:5], shifted_off[:5]))
    for f in failures:
        print("FAIL:", f)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
