"""Two results folders of the same trials (`bodygen run`), one model's
P(true target) side by side: per condition and stop, the mean in each, the
mean paired difference (B - A) over the trials both hold and its 95 %
bootstrap interval (trials resampled, 10 000 draws, seed 1). For comparing
two settings of BodyGen on the same stimuli, as `versus.csv` compares two
models within one run.

    python3 benches/paired.py A/ B/ [MODEL_A] [MODEL_B] [--reached MANIFEST]
    (default bodygen-q10 for both)

--reached splits each condition and stop by the `reached` column of the
stimuli's manifest (`bodygen synth --source planner` writes it: whether the
planner's own reach came within 5 cm of its target), since a reach that
never arrives is a stimulus whose evidence swings with small changes of
the start state.
"""

import argparse
import csv
import random
import sys
from collections import defaultdict


def p_true(folder, model):
    """(environment, stop) -> {trial: P(true target)}."""
    out = defaultdict(dict)
    with open(f"{folder}/posteriors.csv") as f:
        for r in csv.DictReader(f):
            if r["model"] == model and r["shown_target"] == r["target"]:
                out[(r["environment"], float(r["stop"]))][r["trial"]] = float(r["probability"])
    if not out:
        sys.exit(f"{folder}/posteriors.csv: no rows of model {model}")
    return out


def reached(manifest):
    """trial -> "true" or "false", from a planner stimuli manifest."""
    with open(manifest) as f:
        rows = list(csv.DictReader(f))
    if not rows or "reached" not in rows[0]:
        sys.exit(f"{manifest}: no `reached` column (bodygen synth --source planner writes one)")
    return {r["name"]: r["reached"] for r in rows}


def main(a, b, model_a, model_b, manifest):
    pa, pb = p_true(a, model_a), p_true(b, model_b)
    split = reached(manifest) if manifest else None
    rng = random.Random(1)
    print("environment,stop," + ("reached," if split else "") + "trials,mean_a,mean_b,difference,low,high")
    for key in sorted(set(pa) & set(pb)):
        both = sorted(set(pa[key]) & set(pb[key]))
        groups = [("", both)]
        if split:
            if missing := [t for t in both if t not in split]:
                sys.exit(f"{manifest}: no row for trial {missing[0]}")
            groups = [(f"{g},", [t for t in both if split[t] == g]) for g in ("true", "false")]
        for group, trials in groups:
            if not trials:
                continue
            d = [pb[key][t] - pa[key][t] for t in trials]
            n = len(d)
            draws = sorted(sum(d[rng.randrange(n)] for _ in range(n)) / n for _ in range(10_000))
            mean_a = sum(pa[key][t] for t in trials) / n
            mean_b = sum(pb[key][t] for t in trials) / n
            print(
                f"{key[0]},{key[1]},{group}{n},{mean_a:.3f},{mean_b:.3f},{sum(d) / n:+.3f},"
                f"{draws[249]:+.3f},{draws[9749]:+.3f}"
            )


if __name__ == "__main__":
    args = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    args.add_argument("a")
    args.add_argument("b")
    args.add_argument("model_a", nargs="?", default="bodygen-q10")
    args.add_argument("model_b", nargs="?")
    args.add_argument("--reached", metavar="MANIFEST")
    a = args.parse_args()
    main(a.a, a.b, a.model_a, a.model_b or a.model_a, a.reached)
