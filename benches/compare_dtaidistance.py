#!/usr/bin/env python3
"""bodygen's DTW beside dtaidistance's C version (dtw_ndim.distance_fast), one run.

Runs the criterion bench `dtw` (3-D paths of 10 to 200 points; criterion's
medians), then times dtaidistance on the same paths (median of many calls,
as a Python user calls it), and prints both and the ratio.

Needs: pip install dtaidistance numpy; a Rust toolchain. From the repository root:
  python3 benches/compare_dtaidistance.py
"""

import json
import subprocess
import timeit
from pathlib import Path

import dtaidistance
import numpy as np
from dtaidistance import dtw_ndim

ROOT = Path(__file__).resolve().parent.parent
LENGTHS = [10, 25, 50, 100, 200]


def path(n, phase):
    t = np.arange(n) / n
    return np.stack([np.sin(t * 6.0 + phase), np.cos(t * 4.0) * 0.5, t + phase * 0.1], axis=1)


def main():
    subprocess.run(["cargo", "bench", "--bench", "dtw"], cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    print(f"3-D paths, no window; dtaidistance {dtaidistance.__version__} (C)")
    print(f"{'length':>6} {'bodygen µs':>11} {'dtaidistance µs':>16} {'speed-up':>9}")
    for n in LENGTHS:
        est = ROOT / f"target/criterion/dtw/{n}/new/estimates.json"
        ours = json.loads(est.read_text())["median"]["point_estimate"] / 1e3
        a, b = path(n, 0.0), path(n, 0.3)
        number = max(10, 200_000 // (n * n))
        runs = timeit.repeat(lambda: dtw_ndim.distance_fast(a, b), number=number, repeat=7)
        theirs = sorted(runs)[3] / number * 1e6
        print(f"{n:>6} {ours:>11.2f} {theirs:>16.2f} {theirs / ours:>9.2f}")


if __name__ == "__main__":
    main()
