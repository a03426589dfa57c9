#!/usr/bin/env python3
"""How far does Experiment 2 move the targets? For a stimulus set written by
`bodygen synth --experiment exp1 --out DIR`, the distance in the table's
plane from each trial's grid target to the reaching wrist's keypoint in the
recording's last frame (what `end-points` moves the target to, but read from
the noisy keypoint rather than the IK fit: the 1 cm keypoint noise is
included), per scene and over all trials: median, 90th percentile, largest.

    python3 benches/end_shift.py DIR

The grid (scenes/make_scenes.py): target id = 6 * row + column + 1, x =
-0.55 + 0.22 column, y = -0.2 + 0.2 row, m.
"""
import csv
import statistics
import sys
from pathlib import Path


def grid(target):
    row, col = divmod(target - 1, 6)
    return -0.55 + 0.22 * col, -0.2 + 0.2 * row


def quantile(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    root = Path(sys.argv[1])
    shifts = {}
    for r in csv.DictReader(open(root / "manifest.csv")):
        last = list(csv.DictReader(open(root / f"{r['name']}.csv")))[-1]
        side = "l" if r["hand"] == "left" else "r"
        x, y = float(last[f"{side}_wrist.x"]), float(last[f"{side}_wrist.y"])
        gx, gy = grid(int(r["target"]))
        shifts.setdefault(r["environment"], []).append(100 * ((x - gx) ** 2 + (y - gy) ** 2) ** 0.5)
    shifts["all"] = [s for v in shifts.values() for s in v]
    print("| scene | trials | median | 90th percentile | largest |")
    print("|---|---|---|---|---|")
    for scene, s in shifts.items():
        print(f"| {scene} | {len(s)} | {statistics.median(s):.1f} cm | {quantile(s, 0.9):.1f} cm | {max(s):.1f} cm |")


if __name__ == "__main__":
    main()
