#!/usr/bin/python3
"""Derives the bottom-echo and speckle statistics of the real EK60 38 kHz recording
(../shared/data/echo/echogram_hac_2015/D20150510-T202500_38kHz_Sv.csv, Sv after the sounder's
20 log R TVG, 0.0974 m samples, the sounder's own bottom pick per ping) and writes them as a few
numbers to tests/data/echo/ek60_hac2015_38k_stats.json. Only derived numbers are written: the
recording itself (GPL-3, from the CRAN echogram package) is not copied.

The same definitions are applied to the engine's pings in tests/unit/core_echo_calibration_test.cpp:
  - peak: the strongest sample within [pick - 1 m, pick + 3 m];
  - -10 dB thickness: (number of contiguous samples around the peak with Sv >= peak - 10 dB)
    times the sample step;
  - peak below the leading edge: peak range - the sounder's bottom pick;
  - speckle std: standard deviation of Sv (dB) over the samples inside the diffuse layer 30-55 m
    (acoustics.md §1.12), after removing the mean Sv profile (each sample range's mean over the
    pings, so the layer's depth structure does not count), pooled over pings and ranges.

Usage: scripts/echo_calibration.py [CSV] [OUT_JSON]
"""
import csv
import json
import math
import os
import statistics
import sys

here = os.path.dirname(os.path.abspath(__file__))
csv_path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
    here, "..", "..", "shared", "data", "echo", "echogram_hac_2015", "D20150510-T202500_38kHz_Sv.csv")
out_path = sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "..", "tests", "data", "echo", "ek60_hac2015_38k_stats.json")


def quantile(xs, q):
    xs = sorted(xs)
    pos = q * (len(xs) - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(xs) - 1)
    return xs[lo] + (pos - lo) * (xs[hi] - xs[lo])


with open(csv_path, newline="") as f:
    rows = csv.reader(f)
    header = next(rows)
    ranges = [float(h) for h in header[3:]]
    step = (ranges[-1] - ranges[0]) / (len(ranges) - 1)
    thickness, offset, picks, resid, rows_sv = [], [], [], [], []
    for row in rows:
        pick = float(row[2])
        sv = [float(v) if v != "" else None for v in row[3:]]
        lo = next(i for i, r in enumerate(ranges) if r >= pick - 1.0)
        hi = next(i for i, r in enumerate(ranges) if r >= pick + 3.0)
        cand = [(v, i) for i, v in enumerate(sv[lo:hi], lo) if v is not None]
        if not cand:
            continue
        peak, kp = max(cand)
        a = kp
        while a > 0 and sv[a - 1] is not None and sv[a - 1] >= peak - 10.0:
            a -= 1
        b = kp
        while b + 1 < len(sv) and sv[b + 1] is not None and sv[b + 1] >= peak - 10.0:
            b += 1
        thickness.append((b - a + 1) * step)
        offset.append(ranges[kp] - pick)
        picks.append(pick)
        rows_sv.append(sv)

# Diffuse layer 30-55 m: residuals about the mean profile.
layer = [i for i, r in enumerate(ranges) if 30.0 <= r < 55.0]
for i in layer:
    vals = [sv[i] for sv in rows_sv if sv[i] is not None]
    m = sum(vals) / len(vals)
    resid.extend(v - m for v in vals)

out = {
    "source": "derived from echogram_hac_2015/D20150510-T202500_38kHz_Sv.csv by scripts/echo_calibration.py",
    "sounder": {"frequency_hz": 38000, "beam_width_deg": 12.5, "pulse_length_s": 0.000512,
                "sound_speed_mps": 1522.1, "sample_step_m": round(step, 5)},
    "pings": len(thickness),
    "bottom_pick_median_m": round(statistics.median(picks), 3),
    "thickness_10db_median_m": round(statistics.median(thickness), 3),
    "thickness_10db_q25_m": round(quantile(thickness, 0.25), 3),
    "thickness_10db_q75_m": round(quantile(thickness, 0.75), 3),
    "peak_below_pick_median_m": round(statistics.median(offset), 3),
    "speckle_std_db": round(statistics.pstdev(resid), 3),
    "speckle_samples": len(resid),
}
with open(out_path, "w") as f:
    json.dump(out, f, indent=2)
    f.write("\n")
print(json.dumps(out, indent=2))
