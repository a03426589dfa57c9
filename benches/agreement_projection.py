"""How many planner runs BodyGen's posterior needs for two seeds to agree:
a projection from two results folders of the same trials run with two
`bodygen_seed`s (what `bodygen agreement` compares).

Per trial and stop, the two seeds' log-posteriors over the targets, each
centred over the targets (the normaliser is common to all targets), differ
by the planner's draw d. One seed's draw spread at today's runs R is taken
per (trial, target): the trial's own scale, sd_g(d) / sqrt(2), times the
targets' profile by their rank in the seeds' mean, pooled over the trials
of the condition and stop; the draw's correlation between targets is pooled
the same way (neighbouring targets' plans share their noise). The seeds'
mean is the signal, its spread shrunk by the part the draw adds, so that
the projection does not start from gaps the draw made. Then R is multiplied
by c: the draw's spread falls as 1/sqrt(c) (the evidence is the mean DTW
over the runs, each run's noise independent), and two new seeds are drawn
as signal + Gaussian noise of that spread and correlation, 200 times.

Printed per condition and stop: the share of trials whose most probable
target is the same, r(ln P) over (trial, target) and the mean total
variation, measured (the two folders; the same figures as `bodygen
agreement`) and projected at c = 1 (a check on the model), 2, 4, 8, 16, 32,
as rows of benches/convergence.sh's CSV (setting `measured` or
`projected`, compute in rollouts per window and goal: today's x c), which
benches/convergence_plot.py draws.

    python3 benches/agreement_projection.py A[,A2...] B[,B2...] [MODEL] [--rollouts N]
        MODEL: default bodygen-q10; N: the runs' rollouts per window and goal,
        K x R x MPPI iterations (default 256, BodyGen's defaults 64 x 2 x 2)

Each side is one or more results folders (comma-separated: e.g. a run of
Standing and Obstacle and another of Sitting).
"""

import argparse
import csv
import sys
from collections import defaultdict

import numpy as np

MULTIPLES = [1, 2, 4, 8, 16, 32]
DRAWS = 200


def log_posteriors(folders, model, with_targets=False):
    """(environment, stop) -> {trial: ln P over the targets in target order};
    with `with_targets`, also (environment, stop) -> {trial: those target
    ids, ascending}."""
    rows = defaultdict(lambda: defaultdict(dict))
    for folder in folders.split(","):
        with open(f"{folder}/posteriors.csv") as f:
            for r in csv.DictReader(f):
                if r["model"] == model:
                    key = (r["environment"], float(r["stop"]))
                    rows[key][r["trial"]][int(r["shown_target"])] = float(r["probability"])
    if not rows:
        sys.exit(f"{folders}: no posterior rows of model {model}")
    out, ids = defaultdict(dict), defaultdict(dict)
    for key, trials in rows.items():
        for trial, p in trials.items():
            targets = sorted(p)
            out[key][trial] = np.log(np.maximum([p[t] for t in targets], 1e-300))
            ids[key][trial] = targets
    return (out, ids) if with_targets else out


def centred(x):
    return x - x.mean(axis=-1, keepdims=True)


def normalised(x):
    """log-softmax over the last axis."""
    m = x.max(axis=-1, keepdims=True)
    return x - m - np.log(np.exp(x - m).sum(axis=-1, keepdims=True))


def agreement(la, lb):
    """Same top target (share of trials) and r(ln P) over (trial, target)."""
    same = (la.argmax(axis=-1) == lb.argmax(axis=-1)).mean(axis=-1)
    a = la.reshape(la.shape[:-2] + (-1,))
    b = lb.reshape(lb.shape[:-2] + (-1,))
    a = a - a.mean(axis=-1, keepdims=True)
    b = b - b.mean(axis=-1, keepdims=True)
    r = (a * b).sum(axis=-1) / np.sqrt((a * a).sum(axis=-1) * (b * b).sum(axis=-1))
    return same, r


def draw_spread(d, mean):
    """One seed's draw spread for each (trial, target), from the two seeds'
    difference d: pooled over the trials of a condition and stop by the
    target's rank in the mean (the top targets' evidence varies less from
    draw to draw than the far ones')."""
    rank = (-mean).argsort(axis=-1).argsort(axis=-1)
    # Each trial's own scale (some trials' plans part far more than others')
    # times the targets' profile by rank, pooled over the trials after
    # dividing out their scales.
    scale = d.std(axis=-1, ddof=1, keepdims=True) / np.sqrt(2)
    scale = np.maximum(scale, 1e-12)
    unit = d / scale
    by_rank = np.array([np.sqrt((unit[rank == k] ** 2).mean() / 2) for k in range(d.shape[-1])])
    return scale * by_rank[rank]


def total_variation(la, lb):
    """Mean total-variation distance between the two posteriors over the trials."""
    return 0.5 * np.abs(np.exp(la) - np.exp(lb)).sum(axis=-1).mean(axis=-1)


def main(side_a, side_b, model, rollouts):
    pa, pb = log_posteriors(side_a, model), log_posteriors(side_b, model)
    rng = np.random.default_rng(1)
    print("setting,rollouts_per_window_goal,environment,stop,model,trials,same_argmax,log_posterior_r,mean_total_variation")
    for key in sorted(set(pa) & set(pb)):
        trials = sorted(set(pa[key]) & set(pb[key]))
        la = np.array([pa[key][t] for t in trials])
        lb = np.array([pb[key][t] for t in trials])
        row = f"{rollouts},{key[0]},{key[1]},{model},{len(trials)}"
        same, r = agreement(la, lb)
        print(f"measured,{row},{same:.2f},{r:.3f},{total_variation(la, lb):.3f}")
        ca, cb = centred(la), centred(lb)
        d = ca - cb
        mean = (ca + cb) / 2
        draw_sd = draw_spread(d, mean)
        spread = mean.std(axis=-1, ddof=1, keepdims=True)
        shrink = np.sqrt(np.clip(1 - (draw_sd**2).mean(axis=-1, keepdims=True) / 2 / np.maximum(spread**2, 1e-300), 0, 1))
        signal = mean * shrink
        # The draw's correlation between targets, pooled over the trials (the
        # targets are the same in every trial of a condition; neighbours'
        # plans share their noise), shrunk halfway to none so that a few
        # trials still give a full-rank matrix.
        corr = np.corrcoef(d, rowvar=False)
        corr = 0.5 * corr + 0.5 * np.eye(corr.shape[0])
        root = np.linalg.cholesky(corr)
        for c in MULTIPLES:
            white = rng.standard_normal((2, DRAWS) + signal.shape)
            noise = (white @ root.T) * draw_sd / np.sqrt(c)
            na, nb = normalised(signal + noise[0]), normalised(signal + noise[1])
            same, r = agreement(na, nb)
            row = f"{rollouts * c},{key[0]},{key[1]},{model},{len(trials)}"
            print(f"projected,{row},{same.mean():.2f},{r.mean():.3f},{total_variation(na, nb).mean():.3f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("side_a", help="results folder(s) of one seed, comma-separated")
    parser.add_argument("side_b", help="results folder(s) of the other seed, comma-separated")
    parser.add_argument("model", nargs="?", default="bodygen-q10")
    parser.add_argument("--rollouts", type=int, default=256, help="rollouts per window and goal of the runs")
    args = parser.parse_args()
    main(args.side_a, args.side_b, args.model, args.rollouts)
