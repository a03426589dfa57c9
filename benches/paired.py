"""Two results folders of the same trials (`bodygen run`), one model's
P(true target) side by side: per condition and stop, the mean in each, the
mean paired difference (B - A) over the trials both hold and its 95 %
bootstrap interval (trials resampled, 10 000 draws, seed 1). For comparing
two settings of BodyGen on the same stimuli, as `versus.csv` compares two
models within one run.

    python3 benches/paired.py A/ B/ [MODEL_A] [MODEL_B]   (default bodygen-q10 for both)
"""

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


def main(a, b, model_a, model_b):
    pa, pb = p_true(a, model_a), p_true(b, model_b)
    rng = random.Random(1)
    print("environment,stop,trials,mean_a,mean_b,difference,low,high")
    for key in sorted(set(pa) & set(pb)):
        trials = sorted(set(pa[key]) & set(pb[key]))
        d = [pb[key][t] - pa[key][t] for t in trials]
        n = len(d)
        draws = sorted(sum(d[rng.randrange(n)] for _ in range(n)) / n for _ in range(10_000))
        mean_a = sum(pa[key][t] for t in trials) / n
        mean_b = sum(pb[key][t] for t in trials) / n
        print(f"{key[0]},{key[1]},{n},{mean_a:.3f},{mean_b:.3f},{sum(d) / n:+.3f},{draws[249]:+.3f},{draws[9749]:+.3f}")


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4, 5):
        sys.exit(__doc__)
    model_a = sys.argv[3] if len(sys.argv) > 3 else "bodygen-q10"
    model_b = sys.argv[4] if len(sys.argv) > 4 else model_a
    main(sys.argv[1], sys.argv[2], model_a, model_b)
