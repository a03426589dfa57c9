"""Seed agreement of BodyGen when each evidence row's planner runs are
combined by another statistic than their mean (the paper's): is the draw
that parts two seeds a few wild runs, which a robust statistic would set
aside?

From a benches/convergence.sh ladder of seeds at R 2 (its folders seed1,
seed2, …), each group of G seeds that a split uses is combined: per
evidence row (trial, window, goal) its 2·G runs' DTW distances, recovered
from each seed's mean and sd (two runs lie at mean ± sd/√2), give one value
by STATISTIC. That value is written as the mean of two of the group's
seeds' folders (sd 0), and `bodygen pool` of the two computes the
posteriors from it as BodyGen does. Then the two groups of each split (by
default every way to choose two disjoint groups; `--splits`,
benches/seed_splits.py) are compared: the mean share of trials with the
same most probable target and r(ln P), per condition and stop, as one CSV
row each.
STATISTIC `mean` gives the ladder's own figures (a check). Also written:
OUT/flips-STATISTIC-G.csv, per condition, stop and trial that the pairs
do not all agree on, the share of the pairs that name different targets,
and the top two targets of all the seeds combined with their posterior
probabilities (where two seeds part: a near tie, or one seed's draw).

    python3 benches/run_statistic.py LADDER STATISTIC G OUT [--bodygen BIN] [--splits MODE]
        STATISTIC: mean, median, trimmed (without the largest and the
        smallest run) or drop-largest; G: seeds a side, at most half the
        ladder's (1 with `mean` only: the seeds' own folders)
"""

import argparse
import copy
import json
import os
import shutil
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from agreement_projection import agreement, log_posteriors  # noqa: E402
from seed_splits import splits as seed_splits  # noqa: E402

STATISTICS = {
    "mean": np.mean,
    "median": np.median,
    "trimmed": lambda v: np.sort(v)[1:-1].mean(),
    "drop-largest": lambda v: np.sort(v)[:-1].mean(),
}


def trials(ladder, seed):
    folder = f"{ladder}/seed{seed}/trials"
    if not os.path.isdir(folder):
        sys.exit(f"{folder}: missing (benches/convergence.sh makes it)")
    return {f: json.load(open(f"{folder}/{f}")) for f in sorted(os.listdir(folder))}


def runs_of(row):
    """The two runs' distances of a seed's evidence row."""
    half = row["sd"] / np.sqrt(2)
    return [row["mean"] - half, row["mean"] + half]


def combined(ladder, data, group, statistic, out, bodygen):
    """The pooled folder of `group` with each row the statistic of its runs."""
    if len(group) == 1:
        return f"{ladder}/seed{group[0]}"
    name = f"{out}/{statistic}-" + "_".join(map(str, group))
    if os.path.exists(f"{name}/posteriors.csv"):
        return name
    combine = STATISTICS[statistic]
    halves = []
    for k, seed in enumerate(group[:2]):
        half = f"{name}.part{k}"
        shutil.rmtree(half, ignore_errors=True)
        os.makedirs(f"{half}/trials")
        shutil.copy(f"{ladder}/seed{seed}/run.json", half)
        for f, trial in data[seed].items():
            trial = copy.deepcopy(trial)
            for i, row in enumerate(trial["evidence"]):
                runs = []
                for g in group:
                    other = data[g][f]["evidence"][i]
                    if (other["q"], other["start"], other["frames"], other["goal"]) != (row["q"], row["start"], row["frames"], row["goal"]):
                        sys.exit(f"{f}: evidence row {i + 1} differs between seeds {seed} and {g}")
                    runs += runs_of(other)
                row["mean"], row["sd"] = float(combine(np.array(runs))), 0.0
            json.dump(trial, open(f"{half}/trials/{f}", "w"))
        halves.append(half)
    shutil.rmtree(name, ignore_errors=True)
    subprocess.run([bodygen, "pool", "--out", name] + halves, check=True, capture_output=True)
    for half in halves:
        shutil.rmtree(half)
    return name


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("ladder")
    parser.add_argument("statistic", choices=sorted(STATISTICS))
    parser.add_argument("seeds_a_side", type=int)
    parser.add_argument("out")
    parser.add_argument("--bodygen", help="the binary (default: LADDER/bodygen)")
    parser.add_argument("--model", default="bodygen-q10")
    parser.add_argument("--splits", default="all", help="which splits of the seeds: all (default), disjoint or draw:K (benches/seed_splits.py)")
    args = parser.parse_args()
    bodygen = args.bodygen or f"{args.ladder}/bodygen"
    os.makedirs(args.out, exist_ok=True)
    seeds = sorted(int(d[4:]) for d in os.listdir(args.ladder) if d.startswith("seed") and d[4:].isdigit())
    g = args.seeds_a_side
    if not 1 <= g <= len(seeds) // 2 or (g == 1 and args.statistic != "mean"):
        sys.exit(f"{g} seeds a side: give 1 (with mean) to {len(seeds) // 2}, half of the {len(seeds)} seeds in {args.ladder}")
    data = {s: trials(args.ladder, s) for s in seeds}
    try:
        splits = seed_splits(seeds, g, args.splits)
    except ValueError as e:
        sys.exit(str(e))
    groups = sorted({group for split in splits for group in split})
    post = {group: log_posteriors(combined(args.ladder, data, group, args.statistic, args.out, bodygen), args.model) for group in groups}
    all_seeds = combined(args.ladder, data, tuple(seeds), args.statistic, args.out, bodygen)
    everyone, ids = log_posteriors(all_seeds, args.model, with_targets=True)
    flips_csv = f"{args.out}/flips-{args.statistic}-{g}.csv"
    with open(flips_csv, "w") as flips:
        flips.write("environment,stop,trial,differ_share,first,second,p_first,p_second\n")
        print("statistic,runs_a_side,environment,stop,pairs,same_argmax,same_argmax_min,same_argmax_max,log_posterior_r")
        for key in sorted(post[groups[0]]):
            names = sorted(post[groups[0]][key])
            cells = []
            for a, b in splits:
                la = np.array([post[a][key][t] for t in names])
                lb = np.array([post[b][key][t] for t in names])
                cells.append((*agreement(la, lb), la.argmax(axis=-1) != lb.argmax(axis=-1)))
            same = np.array([c[0] for c in cells])
            r = np.array([c[1] for c in cells])
            differ = np.sum([c[2] for c in cells], axis=0)
            print(f"{args.statistic},{2 * g},{key[0]},{key[1]},{len(cells)},{same.mean():.4f},{same.min():.3f},{same.max():.3f},{r.mean():.4f}")
            for t, n in zip(names, differ):
                if n:
                    p = np.exp(everyone[key][t])
                    first, second = np.argsort(-p)[:2]
                    target = ids[key][t]
                    flips.write(f"{key[0]},{key[1]},{t},{n / len(splits):.3f},{target[first]},{target[second]},{p[first]:.3f},{p[second]:.3f}\n")
    print(f"trials the pairs part on: {flips_csv}", file=sys.stderr)


if __name__ == "__main__":
    main()
