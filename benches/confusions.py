"""Where each model's most probable target lies relative to the true one,
in the 3 x 6 grid of targets: per condition, model and stop, the share of
trials whose most probable target is in the true target's column (left to
right, x) and in its row (near to far, y), and the mean offset of the most
probable target from the true one (outward: away from the body's midline,
m; farther: m). A model that tells the side of a reach but not its length
gets the column and misses the row.

    python3 benches/confusions.py RESULTS/ [MODEL ...] [--targets 2,5,8]
    (default: every model, every trial; --targets keeps the trials of those
    true targets)

RESULTS is a `bodygen run` folder (its posteriors.csv); the targets'
positions are read from scenes/environments/<condition>.xml (sites
target_1 ... target_18), so the script runs from a checkout.
"""

import argparse
import csv
import functools
import re
import statistics
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@functools.cache
def targets(environment):
    """target id -> (x, y), m, from the environment's MJCF."""
    xml = (ROOT / "scenes" / "environments" / f"{environment}.xml").read_text()
    found = {
        int(m.group(1)): tuple(float(v) for v in m.group(2).split()[:2])
        for m in re.finditer(r'<site name="target_(\d+)"[^>]*pos="([^"]+)"', xml)
    }
    if not found:
        sys.exit(f"{environment}.xml: no target sites")
    return found


def main(folder, models, keep):
    posteriors = defaultdict(dict)
    with open(f"{folder}/posteriors.csv") as f:
        for r in csv.DictReader(f):
            key = (r["environment"], r["model"], float(r["stop"]), r["trial"], int(r["target"]))
            posteriors[key][int(r["shown_target"])] = float(r["probability"])
    rows = defaultdict(list)
    for (env, model, stop, _, true), p in posteriors.items():
        if (models and model not in models) or (keep and true not in keep):
            continue
        pos = targets(env)
        xs = sorted({x for x, _ in pos.values()})
        ys = sorted({y for _, y in pos.values()})
        best = max(p, key=p.get)
        (tx, ty), (bx, by) = pos[true], pos[best]
        outward = 1.0 if tx > statistics.mean(xs) else -1.0
        rows[(env, model, stop)].append(
            (xs.index(bx) == xs.index(tx), ys.index(by) == ys.index(ty), outward * (bx - tx), by - ty)
        )
    print("| condition | model | stop | trials | right column | right row | outward | farther |")
    print("|---|---|---|---|---|---|---|---|")
    for (env, model, stop), r in sorted(rows.items()):
        n = len(r)
        print(
            f"| {env} | {model} | {stop * 100:.0f} % | {n} | {sum(c for c, *_ in r) / n:.2f} "
            f"| {sum(w for _, w, *_ in r) / n:.2f} | {statistics.mean(o for *_, o, _ in r):+.3f} "
            f"| {statistics.mean(f for *_, f in r):+.3f} |"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results")
    parser.add_argument("models", nargs="*")
    parser.add_argument("--targets", default="", help="comma-separated true targets to keep")
    args = parser.parse_args()
    keep = {int(t) for t in args.targets.split(",") if t.strip()}
    main(args.results, set(args.models), keep)
