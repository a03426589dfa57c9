#!/usr/bin/env python3
"""Checks the six neutral-start plans that benches/reaches.sh writes, from the
plan CSVs alone (independently of what `bodygen plan` says about them):

- the nearer wrist's closest approach to each target's reach point (5 cm above
  the target site of the environment's MJCF), how many come within 5 cm;
- of those that come within 5 cm, how long before the trial of the same
  scene, actor and target in Experiment 1's manifest ends they first do (the
  least slack; negative: after the trial's end);
- over the Obstacle panel: whether any wrist step crosses the panel's plane
  below its top within its width (through it), and whether every far reach
  (row 2, targets 13-18) crosses it above its top (over it).

    benches/reaches.py WORK     (WORK holds <scene>-<actor>.csv / .log and manifest.csv)
"""
import csv
import math
import re
import statistics
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REACH_CLEARANCE = 0.05  # m above the target's centre (`scene::REACH_CLEARANCE`)
WITHIN = 0.05  # m


def floats(text):
    return [float(x) for x in text.split()]


def environment(scene):
    world = ET.parse(ROOT / "scenes" / "environments" / f"{scene}.xml").getroot()
    targets = {}
    for site in world.iter("site"):
        name = site.get("name", "")
        if name.startswith("target_"):
            x, y, z = floats(site.get("pos"))
            targets[int(name[len("target_"):])] = (x, y, z + REACH_CLEARANCE)
    panel = next((g for g in world.iter("geom") if g.get("name") == "panel"), None)
    if panel is not None:
        panel = (floats(panel.get("pos")), floats(panel.get("size")))
    return targets, panel


def paths(plan_csv):
    """Per target, the right and left wrists' points (m) at each executed control."""
    out = {}
    for r in csv.DictReader(open(plan_csv)):
        t = int(r["target"])
        pair = out.setdefault(t, ([], []))
        for side, path in zip("rl", pair):
            p = tuple(float(r[f"wrist_{side}.{a}"]) for a in "xyz")
            if all(math.isfinite(c) for c in p):
                path.append((float(r["time"]), p))
    return out


def crossings(path, panel):
    """Where a wrist path crosses the panel's mid-plane within its width: (z, top)."""
    (px, py, pz), (hx, _hy, hz) = panel
    for (_, a), (_, b) in zip(path, path[1:]):
        if (a[1] - py) * (b[1] - py) < 0:
            s = (py - a[1]) / (b[1] - a[1])
            x = a[0] + s * (b[0] - a[0])
            z = a[2] + s * (b[2] - a[2])
            if abs(x - px) <= hx:
                yield z, pz + hz


def main(work):
    work = Path(work)
    duration = {
        (r["environment"], r["actor"], int(r["target"])): float(r["duration_s"])
        for r in csv.DictReader(open(work / "manifest.csv"))
    }
    print("| scene, actor | within 5 cm | median | worst | least slack to the trial's end | time | through the panel | far reaches not over it |")
    print("|---|---|---|---|---|---|---|---|")
    for scene in ("standing", "obstacle", "sitting"):
        targets, panel = environment(scene)
        for actor in ("male", "female"):
            plan = paths(work / f"{scene}-{actor}.csv")
            log = (work / f"{scene}-{actor}.log").read_text()
            seconds = re.search(r"controls\b.*? in ([\d.]+) s", log).group(1)
            closest, slack, through, not_over = {}, [], [], []
            for t, goal in sorted(targets.items()):
                right, left = plan[t]
                nearer = [min(math.dist(goal, r), math.dist(goal, l)) for (_, r), (_, l) in zip(right, left)]
                closest[t] = min(nearer)
                first = next((time for (time, _), d in zip(right, nearer) if d <= WITHIN), None)
                if first is not None:
                    slack.append(duration[(scene, actor, t)] - first)
                if panel is not None:
                    zs = [c for path in (right, left) for c in crossings(path, panel)]
                    through += [t for z, top in zs if z < top]
                    if t >= 13 and not any(z >= top for z, top in zs):
                        not_over.append(t)
            least = f"{min(slack):.2f} s" if slack else "—"
            cm = sorted(d * 100 for d in closest.values())
            misses = [f"{t}: {d * 100:.1f} cm" for t, d in closest.items() if d > WITHIN]
            print(
                f"| {scene}, {actor} | {len(cm) - len(misses)}/{len(cm)} | {statistics.median(cm):.1f} cm "
                f"| {cm[-1]:.1f} cm{' (' + ', '.join(misses) + ')' if misses else ''} | {least} | {seconds} s "
                f"| {(', '.join(map(str, sorted(set(through)))) or 'none') if panel else '—'} "
                f"| {(', '.join(map(str, not_over)) or 'none') if panel else '—'} |"
            )


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
