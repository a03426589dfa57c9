"""Which way does the reaching wrist set off? For one scene and actor, per
target: the horizontal heading of the reaching wrist when it has moved 10,
20 and 30 cm from where it started, less the heading of the straight line
from there to the target, in degrees (+ anticlockwise seen from above), for
the stimuli of a `bodygen synth` folder and, beside them, for the planner's
reaches of a `bodygen plan` CSV from the same start; and the stimulus's walk:
the heading of the body centre's keypoint from its start to its end less the
same line's (where it moves more than 5 cm). The stimuli's wrist
keypoints are smoothed by a 5-frame mean and their start is the mean of the
first 9 frames (0.3 s standing still); the planner's hand is the one the
stimulus used. Last lines: the mean of each column signed outward (+ = set off
farther from the body's midline than the line), and the median (most) of
its size.

    python3 benches/wrist_heading.py STIMULI/ PLAN.csv SCENE ACTOR

PLAN.csv as `bodygen plan --scene SCENE --actor ACTOR --out PLAN.csv` writes
it (every target), or - for none; target positions from
scenes/environments/SCENE.xml.
"""

import csv
import math
import statistics
import sys
from collections import defaultdict

from confusions import targets

DISTANCES = (0.1, 0.2, 0.3)


def headings(path, target):
    """Heading at each distance less the line's, degrees (None: never that far)."""
    x0, y0 = path[0]
    line = math.atan2(target[1] - y0, target[0] - x0)
    out = []
    for d in DISTANCES:
        at = next(((x, y) for x, y in path if math.hypot(x - x0, y - y0) >= d), None)
        if at is None:
            out.append(None)
        else:
            h = math.atan2(at[1] - y0, at[0] - x0)
            out.append((math.degrees(h - line) + 180) % 360 - 180)
    return out


def main(stimuli, plan, scene, actor):
    pos = targets(scene)
    with open(f"{stimuli}/manifest.csv") as f:
        manifest = {r["name"]: r for r in csv.DictReader(f)}
    planned = defaultdict(list)
    if plan != "-":
        with open(plan) as f:
            for r in csv.DictReader(f):
                planned[int(r["target"])].append(r)
    mid = statistics.mean(x for x, _ in pos.values())
    signed = defaultdict(list)
    size = defaultdict(list)
    cell = lambda v: "" if v is None else f"{v:+.1f}"
    print(f"{scene} {actor}: heading less the line's, degrees, at 10 / 20 / 30 cm")
    print("| target | hand | stimulus | planner | stimulus's walk |")
    print("|---|---|---|---|---|")
    for t in sorted(pos):
        name = f"{scene}-{actor}-t{t:02d}"
        if name not in manifest or (plan != "-" and t not in planned):
            continue
        h = "r" if manifest[name]["hand"] == "right" else "l"
        with open(f"{stimuli}/{name}.csv") as f:
            rows = list(csv.DictReader(f))
        raw = [(float(r[f"{h}_wrist.x"]), float(r[f"{h}_wrist.y"])) for r in rows]
        centre = [(float(r["body_center.x"]), float(r["body_center.y"])) for r in rows]
        smooth = []
        for i in range(len(raw)):
            near = raw[max(0, i - 2) : i + 3]
            smooth.append((statistics.mean(p[0] for p in near), statistics.mean(p[1] for p in near)))
        start = (statistics.mean(p[0] for p in smooth[:9]), statistics.mean(p[1] for p in smooth[:9]))
        stimulus = headings([start] + smooth[9:], pos[t])
        c0 = tuple(statistics.mean(p[k] for p in centre[:9]) for k in (0, 1))
        c1 = tuple(statistics.mean(p[k] for p in centre[-6:]) for k in (0, 1))
        walk = None
        if math.hypot(c1[0] - c0[0], c1[1] - c0[1]) > 0.05:
            step = math.atan2(c1[1] - c0[1], c1[0] - c0[0])
            line = math.atan2(pos[t][1] - start[1], pos[t][0] - start[0])
            walk = (math.degrees(step - line) + 180) % 360 - 180
            size[6].append(abs(walk))
        plan_path = [(float(r[f"wrist_{h}.x"]), float(r[f"wrist_{h}.y"])) for r in planned[t]]
        planner = headings(plan_path, pos[t]) if plan_path else [None] * len(DISTANCES)
        sign = 1.0 if pos[t][0] > mid else -1.0
        for k, v in enumerate(stimulus + planner):
            if v is not None:
                signed[k].append(sign * v)
                size[k].append(abs(v))
        print(
            f"| {t} | {h} | {' / '.join(cell(v) for v in stimulus)} "
            f"| {' / '.join(cell(v) for v in planner)} | {cell(walk)} |"
        )
    means = [f"{statistics.mean(signed[k]):+.1f}" if signed[k] else "" for k in range(6)]
    print(f"| outward, mean | | {' / '.join(means[:3])} | {' / '.join(means[3:])} | |")
    sizes = [f"{statistics.median(size[k]):.1f} ({max(size[k]):.1f})" if size[k] else "" for k in range(7)]
    print(
        f"| size, median (most) | | {' / '.join(sizes[:3])} | {' / '.join(sizes[3:6])} "
        f"| {sizes[6]} ({len(size[6])} walk) |"
    )


if __name__ == "__main__":
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    main(*sys.argv[1:])
