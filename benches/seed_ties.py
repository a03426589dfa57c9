#!/usr/bin/env python3
"""Where two seeds name different most probable targets: per stop, how many
trials differ, how many of those pairs are grid neighbours (one row or one
column apart), and how close the top two targets of the two seeds' mean
posterior are there and where the seeds agree.

    python3 benches/seed_ties.py A/ B/     # two results folders of one experiment, other seeds

A near tie of the model's own posterior (the mean of the seeds) is what a
Monte-Carlo draw flips; β3 cannot separate it (the most probable target
depends only on the order of the evidence sums).
"""
import sys

import numpy as np
import pandas as pd


def neighbours(x: int, y: int) -> bool:
    (rx, cx), (ry, cy) = divmod(x - 1, 6), divmod(y - 1, 6)
    return abs(rx - ry) + abs(cx - cy) == 1


def main(a: str, b: str) -> None:
    key = ["trial", "environment", "target", "stop", "shown_target", "model"]
    pa, pb = (pd.read_csv(f"{d}/posteriors.csv") for d in (a, b))
    both = pa[pa.model.str.startswith("bodygen")].merge(
        pb[pb.model.str.startswith("bodygen")], on=key, suffixes=("_a", "_b"))
    print("model,stop,trials,differ,differ_neighbours,gap_differ,gap_agree,within_0.05,within_0.05_differ")
    for (model, stop), d in both.groupby(["model", "stop"]):
        rows = []
        for _, g in d.groupby("trial"):
            g = g.set_index("shown_target")
            ta, tb = g.probability_a.idxmax(), g.probability_b.idxmax()
            mean = np.sort(((g.probability_a + g.probability_b) / 2).values)[::-1]
            rows.append((ta == tb, mean[0] - mean[1], neighbours(ta, tb)))
        t = pd.DataFrame(rows, columns=["agree", "gap", "neighbours"])
        differ = t[~t.agree]
        near = t.gap < 0.05
        print(f"{model},{stop},{len(t)},{len(differ)},{int(differ.neighbours.sum())},"
              f"{differ.gap.median():.3f},{t[t.agree].gap.median():.3f},{int(near.sum())},{int((near & ~t.agree).sum())}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
