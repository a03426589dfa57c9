#!/usr/bin/env python3
"""Whether two seeds' evidence differs window by window or carries over.

    python3 benches/seed_windows.py A/ B/ [ENVIRONMENT]

A and B are `bodygen run` folders of the same trials with different
`bodygen_seed`. BodyGen's posterior at a stop is exp(-β3 Σ mean DTW) over
the windows that end by then, so what the seed adds to it is the sum over
windows of the two runs' difference in mean DTW, each window's difference
taken relative to its mean over the goals (a shift common to every goal
leaves the posterior as it is). Where each window's seed noise is its own,
the sum's spread grows as the square root of the windows; where a window's
plans inherit the last one's draw (`bodygen_warm_start`), consecutive
windows' differences correlate and the sum's spread grows faster.

Prints, per window of the first length q in the folders (whole windows
only, in order of their first frame): the sd over (trial, goal) of the
centred seed difference, in metres of DTW; its correlation with the next
window's; and the sd of the running sum up to that window.
"""
import sys

import numpy as np
import pandas as pd


def centred_difference(a: str, b: str, environment: str | None) -> pd.DataFrame:
    """(trial, goal) × window start: A's mean DTW less B's, less its mean over goals."""
    def load(folder: str) -> pd.Series:
        e = pd.read_csv(f"{folder}/evidence.csv")
        e = e[(e.window_frames == e.q) & (e.q == e.q.min())]
        if environment:
            e = e[e.environment == environment]
        if e.empty:
            sys.exit(f"{folder}/evidence.csv: no whole windows" + (f" in {environment}" if environment else ""))
        return e.set_index(["trial", "goal", "window_start"]).mean_dtw

    d = (load(a) - load(b)).dropna()
    if d.empty:
        sys.exit(f"{a} and {b} share no windows: not runs of the same trials")
    d -= d.groupby(level=["trial", "window_start"]).transform("mean")
    return d.unstack("window_start").sort_index(axis=1)


def main(a: str, b: str, environment: str | None) -> None:
    w = centred_difference(a, b, environment)
    running = w.fillna(0.0).cumsum(axis=1)
    print("window_start,pairs,sd_difference_m,correlation_with_next,sd_running_sum_m")
    columns = list(w.columns)
    for i, start in enumerate(columns):
        pairs = int(w[start].notna().sum())
        nxt = ""
        if i + 1 < len(columns):
            both = w[[start, columns[i + 1]]].dropna()
            if len(both) > 2:
                nxt = f"{np.corrcoef(both.iloc[:, 0], both.iloc[:, 1])[0, 1]:.3f}"
        print(f"{start},{pairs},{w[start].std():.4f},{nxt},{running[start].std():.4f}")


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], sys.argv[3] if len(sys.argv) == 4 else None)
