#!/usr/bin/env python3
"""How far the planner's draw moves BodyGen's choice between its two leading
targets, against how far apart the model puts them: the measure that decides
whether two seeds name the same most probable target, on a continuous scale
(the share of trials that agree moves by 3 % a trial on 36).

    python3 benches/seed_noise.py A[,A2...] B[,B2...] [MODEL] [--from 0.5] [--targets 2,5,8] [--conditions standing,obstacle]

A and B are `bodygen run` folders of the same trials run with two
`bodygen_seed`s (each side one or more folders, comma-separated: e.g. a
Standing run and an Obstacle run); `--targets` keeps the trials of those
recorded targets and `--conditions` those conditions (a subset run against
the same trials of a whole one). Per trial and stop from `--from` on, the
two leading targets of the seeds' mean log-posterior; their gap there (the
model's), and the difference between the two seeds' gaps between the same
two targets (the draw's), both in nats (β3 × metres of summed mean DTW).
Printed per condition (and over them all): trials × stops, the median
draw, the median gap and their ratio (a smaller ratio: fewer near ties that
a draw flips) with its 95 % bootstrap interval over the cells, the share
with the same most probable target, and the mean P(true target) over both
seeds.
"""

import argparse
import csv
import os
import sys
from collections import defaultdict

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from agreement_projection import log_posteriors  # noqa: E402


def true_targets(folders):
    """trial -> the target it reaches for."""
    out = {}
    for folder in folders.split(","):
        with open(f"{folder}/posteriors.csv") as f:
            for r in csv.DictReader(f):
                out[r["trial"]] = int(r["target"])
    return out


def ratio_interval(draw, gap, resamples=2000):
    """95 % bootstrap interval of median(draw) / median(gap), the cells
    resampled with replacement (a fixed seed: the same folders print the
    same interval)."""
    rng = np.random.default_rng(0)
    ratios = []
    for _ in range(resamples):
        k = rng.integers(0, len(draw), len(draw))
        ratios.append(np.median(draw[k]) / np.median(gap[k]))
    return np.percentile(ratios, [2.5, 97.5])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("model", nargs="?", default="bodygen-q10")
    parser.add_argument("--from", dest="first", type=float, default=0.5)
    parser.add_argument("--targets", type=lambda t: {int(x) for x in t.split(",")})
    parser.add_argument("--conditions", type=lambda c: set(c.split(",")))
    args = parser.parse_args()
    (la, ids), lb = log_posteriors(args.a, args.model, True), log_posteriors(args.b, args.model)
    truth = true_targets(args.a)
    rows = defaultdict(lambda: defaultdict(list))
    for key in sorted(la):
        environment, stop = key
        if stop < args.first - 1e-9 or (args.conditions and environment not in args.conditions):
            continue
        for trial, a in la[key].items():
            if args.targets is not None and truth[trial] not in args.targets:
                continue
            b = lb.get(key, {}).get(trial)
            if b is None:
                sys.exit(f"{args.b}: no {args.model} posterior of {trial} at {stop}")
            mean = (a + b) / 2
            first, second = np.argsort(-mean)[:2]
            out = rows[environment]
            out["gap"].append(mean[first] - mean[second])
            out["draw"].append(abs((a[first] - a[second]) - (b[first] - b[second])))
            out["same"].append(a.argmax() == b.argmax())
            true = ids[key][trial].index(truth[trial])
            out["p_true"].extend([np.exp(a[true]), np.exp(b[true])])
    if not rows:
        sys.exit(f"{args.a}: no trial of those targets and conditions from the {args.first} stop on")
    if len(rows) > 1:
        every = defaultdict(list)
        for out in list(rows.values()):
            for measure, values in out.items():
                every[measure].extend(values)
        rows["all"] = every
    print("condition,cells,median_draw_nats,median_gap_nats,ratio,ratio_low,ratio_high,same_top,mean_p_true")
    for environment, out in rows.items():
        draw, gap = np.array(out["draw"]), np.array(out["gap"])
        low, high = ratio_interval(draw, gap)
        print(
            f"{environment},{len(gap)},{np.median(draw):.3f},{np.median(gap):.3f},"
            f"{np.median(draw) / np.median(gap):.2f},{low:.2f},{high:.2f},"
            f"{np.mean(out['same']):.3f},{np.mean(out['p_true']):.3f}"
        )


if __name__ == "__main__":
    main()
