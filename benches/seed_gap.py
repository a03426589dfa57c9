#!/usr/bin/env python3
"""How far apart two seeds' plans are where the wrist has gone a set distance.

    python3 benches/seed_gap.py A.csv B.csv [--travel 0.15]

A and B are `bodygen plan --out` wrist paths of the same scene, actor, start
and targets planned with different seeds (columns target, step, time,
wrist_r.x ... wrist_l.z). For each target: the active wrist (the one that
moved farther in A) is followed in both plans to the first point where it is
`travel` metres from its start (interpolated between controls); the gap is
the distance between the two plans' points there. That is the stretch of a
plan that BodyGen's matched timing lays over a moving window, so the gap is
the seed's share of the evidence. Prints the median and mean gap over the
targets both plans carry that far, and each wrist's median travel after 0.2 s.
Standard library only.
"""
import csv
import math
import statistics
import sys
from collections import defaultdict


def read(path):
    paths = defaultdict(list)
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            paths[int(row["target"])].append(
                (
                    float(row["time"]),
                    tuple(float(row[f"wrist_r.{c}"]) for c in "xyz"),
                    tuple(float(row[f"wrist_l.{c}"]) for c in "xyz"),
                )
            )
    return paths


def moved(path, side):
    start = path[0][1 + side]
    return max(math.dist(p[1 + side], start) for p in path)


def at_travel(path, side, travel):
    """The wrist's point at `travel` metres from its start, or None."""
    start = path[0][1 + side]
    previous = start
    for _, *wrists in path:
        here = wrists[side]
        d0, d1 = math.dist(previous, start), math.dist(here, start)
        if d1 >= travel:
            s = 0.0 if d1 == d0 else (travel - d0) / (d1 - d0)
            return tuple(a + s * (b - a) for a, b in zip(previous, here))
        previous = here
    return None


def travel_after(path, side, seconds):
    start = path[0][1 + side]
    t0 = path[0][0]
    for t, *wrists in path:
        if t - t0 >= seconds - 1e-9:
            return math.dist(wrists[side], start)
    return math.dist(path[-1][1 + side], start)


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    travel = 0.15
    if "--travel" in argv:
        travel = float(argv[argv.index("--travel") + 1])
        args.remove(argv[argv.index("--travel") + 1])
    if len(args) != 2:
        sys.exit(__doc__)
    a, b = read(args[0]), read(args[1])
    gaps, travels = [], []
    for target in sorted(set(a) & set(b)):
        side = max((0, 1), key=lambda s: moved(a[target], s))
        pa, pb = at_travel(a[target], side, travel), at_travel(b[target], side, travel)
        travels.append(travel_after(a[target], side, 0.2))
        if pa is None or pb is None:
            print(f"target {target}: a wrist never goes {travel} m", file=sys.stderr)
            continue
        gaps.append(math.dist(pa, pb))
    if not gaps:
        sys.exit("no target carried that far in both plans")
    print(
        f"targets {len(gaps)}: gap at {100 * travel:.0f} cm travel median "
        f"{100 * statistics.median(gaps):.1f} cm, mean {100 * statistics.fmean(gaps):.1f} cm; "
        f"travel after 0.2 s median {100 * statistics.median(travels):.0f} cm"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
