#!/usr/bin/env python3
"""Does ArviZ's comparison rank the generating model first? For each model
and observer seed, 16 synthetic observers who all answer as that model
(`bodygen observers --mix <model>:1`) of the fitting fixture's results
(kernels-tests/data/fit/results: 36 stimuli, five stops), fitted by
`bodygen.fit` (bootstrap 50, 20 draws per subject and model) and compared by
`FitResult.compare()` (PSIS-LOO). Prints the first and second model, the
elpd gap and its standard error per run, and how often the generator came
first.

    pip install './python[test]'
    python3 benches/arviz_recovery.py [--seeds 1,2,3,4,5]

About two minutes on 2 cores.
"""

import argparse
import tempfile
import warnings
from pathlib import Path

import pandas as pd

import bodygen

ROOT = Path(__file__).resolve().parent.parent
FIXTURE = ROOT / "kernels-tests" / "data" / "fit"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", default="1,2,3,4,5")
    p.add_argument("--subjects", type=int, default=16)
    args = p.parse_args()
    warnings.filterwarnings("ignore")  # PSIS's k-hat warnings: a bootstrap is a rough posterior
    rows = []
    for generator in ["bodygen", "paramh", "linh", "distance"]:
        for seed in (int(s) for s in args.seeds.split(",")):
            d = Path(tempfile.mkdtemp(prefix="bodygen-arviz-"))
            bodygen.cli(
                "observers", "--experiment", str(FIXTURE / "experiment.toml"),
                "--results", str(FIXTURE / "results"), "--subjects", str(args.subjects),
                "--mix", f"{generator}:1", "--seed", str(seed),
                "--out", str(d / "answers.csv"), "--truth", str(d / "truth.csv"),
            )
            fit = bodygen.fit(FIXTURE / "results", d / "answers.csv", bootstrap=50, draws=20, seed=seed)
            c = fit.compare()
            rows.append((generator, seed, c.index[0], c.index[1], float(c.elpd_diff.iloc[1]), float(c.dse.iloc[1])))
            print(f"{generator:>8} seed {seed}: first {c.index[0]}, second {c.index[1]}, "
                  f"gap {rows[-1][4]:.1f} ± {rows[-1][5]:.1f}", flush=True)
    t = pd.DataFrame(rows, columns=["generator", "seed", "first", "second", "gap", "dse"])
    first = t.groupby("generator").apply(lambda g: int((g["first"] == g.name).sum()), include_groups=False)
    print("\nruns in which the generating model was ranked first:")
    for generator, n in first.items():
        print(f"  {generator}: {n} of {len(t[t.generator == generator])}")


if __name__ == "__main__":
    main()
