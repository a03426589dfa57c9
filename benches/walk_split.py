"""Does a model lose where the actor walks? Two reports.

    python3 benches/walk_split.py trials RESULTS/ STIMULI/ [CONDITION] [--at METRES]
    python3 benches/walk_split.py windows ROWS.csv [ROWS.csv ...]

`trials`: the trials of one condition (default sitting) of a `bodygen run`
folder, split by how far the actor walks in the stimulus (the body centre's
keypoint, first frame to last, horizontally; --at, default 0.3 m, is the
split), and each model's mean P(true target) at each stop in each part.
STIMULI is the `bodygen synth` folder the run read (its compact CSVs).

`windows`: for the rows `examples/window_travel --all-goals --out ROWS.csv`
writes, the windows in which the observed wrist is carried along by the walk
(it moves 15 cm or more along x and less than 8 cm across, less than 10 cm
up or down, over the window), which the built-in seated scene's walks along
the table's near edge are: how the observed wrist and the plans moved over
them (medians, m, world frame), and which goal has the least DTW in each.
"""

import argparse
import csv
import math
import statistics
from collections import defaultdict


def walked(stimuli, trial):
    """How far the body centre's keypoint ends from where it started, m."""
    with open(f"{stimuli}/{trial}.csv") as f:
        rows = list(csv.DictReader(f))
    xy = [(float(r["body_center.x"]), float(r["body_center.y"])) for r in rows]
    return math.dist(xy[0], xy[-1])


def trials(args):
    p = defaultdict(dict)  # (model, stop) -> {trial: P(true)}
    with open(f"{args.results}/posteriors.csv") as f:
        for r in csv.DictReader(f):
            if r["environment"] == args.condition and r["shown_target"] == r["target"]:
                p[(r["model"], float(r["stop"]))][r["trial"]] = float(r["probability"])
    names = sorted({t for held in p.values() for t in held})
    if not names:
        raise SystemExit(f"{args.results}: no {args.condition} trials")
    walk = {t: walked(args.stimuli, t) for t in names}
    stops = sorted({s for _, s in p})
    models = sorted({m for m, _ in p})
    parts = [
        (f"walks under {args.at} m", [t for t in names if walk[t] < args.at]),
        (f"walks {args.at} m or more", [t for t in names if walk[t] >= args.at]),
    ]
    for label, part in parts:
        print(f"{args.condition}, {label}: {len(part)} trials")
        if not part:
            continue
        print("  model        " + " ".join(f"{s * 100:>6.0f}%" for s in stops))
        for m in models:
            means = [statistics.mean(p[(m, s)][t] for t in part) for s in stops]
            print(f"  {m:<12} " + " ".join(f"{x:7.3f}" for x in means))


def windows(args):
    by_window = defaultdict(dict)
    for path in args.rows:
        with open(path) as f:
            for r in csv.DictReader(f):
                by_window[(r["trial"], int(r["window"]))][int(r["goal"])] = r
    step = lambda r, who: [float(r[f"{who}_d{a}"]) for a in "xyz"]
    carried = []
    for goals in by_window.values():
        truth = goals[int(next(iter(goals.values()))["truth"])]
        dx, dy, dz = step(truth, "observed")
        if abs(dx) >= 0.15 and abs(dy) < 0.08 and abs(dz) < 0.1:
            carried.append(goals)
    if not carried:
        raise SystemExit("no window in which the wrist is carried by a walk")
    if len(next(iter(carried)).values()) < 18:
        print("(rows of a column's goals only: run window_travel with --all-goals)")
    trials = {next(iter(g.values()))["trial"] for g in carried}
    print(f"{len(carried)} windows carried by a walk, in {len(trials)} trials")

    def medians(rows, who):
        return " ".join(
            f"d{a} {statistics.median(step(r, who)[i] for r in rows):+.2f}"
            for i, a in enumerate("xyz")
        )

    truths = [g[int(next(iter(g.values()))["truth"])] for g in carried]
    print(f"  observed wrist:           {medians(truths, 'observed')}")
    print(f"  true goal's plan:         {medians(truths, 'planned')}")
    rows_of = {"near": range(1, 7), "middle": range(7, 13), "far": range(13, 19)}
    for name, ids in rows_of.items():
        plans = [g[i] for g in carried for i in ids if i in g]
        if plans:
            print(f"  plans to the {name + ' row:':<12} {medians(plans, 'planned')}")
    least = [min(g, key=lambda i: float(g[i]["dtw"])) for g in carried]
    counts = sorted(((least.count(i), i) for i in set(least)), reverse=True)
    true_near = sum(int(next(iter(g.values()))["truth"]) <= 6 for g in carried)
    print(
        "  least DTW: "
        + ", ".join(f"goal {i} in {n}" for n, i in counts)
        + f" (the truth is in the near row in {true_near})"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="report", required=True)
    t = sub.add_parser("trials")
    t.add_argument("results")
    t.add_argument("stimuli")
    t.add_argument("condition", nargs="?", default="sitting")
    t.add_argument("--at", type=float, default=0.3)
    w = sub.add_parser("windows")
    w.add_argument("rows", nargs="+")
    args = parser.parse_args()
    trials(args) if args.report == "trials" else windows(args)


if __name__ == "__main__":
    main()
