"""A researcher's starting point: one condition of Experiment 1 from stimuli
to model comparison.

1. Synthesise the condition's stimuli (the synthetic actor's reaches).
2. Run the models over them (BodyGen plans on the GPU; the heuristics on the CPU).
3. Simulate observers who answer as one model (the generator) would.
4. Fit every model to their answers, compare the models with ArviZ (PSIS-LOO),
   and plot accuracy per stop and the comparison.

    python python/examples/experiment1.py --out /tmp/exp1-obstacle
    python python/examples/experiment1.py --condition sitting --targets 1,4,8,12,15 \
        --models distance,linh,paramh --generator paramh --out /tmp/quick

The full condition with BodyGen takes about a minute per trial on two CPU
cores with a software adapter (lavapipe); a real GPU is much faster.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: figures go to files
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import bodygen  # noqa: E402


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--condition", default="obstacle", choices=["standing", "sitting", "obstacle"])
    p.add_argument("--actor", default="male", choices=["male", "female"])
    p.add_argument("--targets", default="1-18", help="target ids: 1-18, or a list such as 1,4,8")
    p.add_argument("--models", default="bodygen,distance,linh,paramh")
    p.add_argument("--generator", default="bodygen", help="the model the observers answer as")
    p.add_argument("--subjects", type=int, default=20)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", type=Path, required=True)
    return p.parse_args()


def target_ids(text: str) -> list[int]:
    if "-" in text:
        first, last = (int(x) for x in text.split("-"))
        return list(range(first, last + 1))
    return [int(x) for x in text.split(",")]


def main() -> None:
    args = parse_args()
    models = args.models.split(",")
    if args.generator not in models:
        raise SystemExit(f"--generator {args.generator} must be one of --models {args.models}")
    targets = target_ids(args.targets)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    print("adapter:", bodygen.adapter())

    # 1. Stimuli: the synthetic actor's reaches to each target.
    trials = ",".join(f"{args.condition}-{args.actor}-t{t:02d}" for t in targets)
    recordings = out / "recordings"
    bodygen.cli("synth", "--experiment", "exp1", "--trials", trials, "--seed", str(args.seed),
                "--out", str(recordings))

    # 2. The condition as an experiment of its own: Experiment 1's stops.
    experiment = out / "condition.toml"
    experiment.write_text(
        f'name = "exp1-{args.condition}"\n'
        f'description = "Experiment 1, {args.condition}, {args.actor} actor"\n'
        "stops = [0.2, 0.35, 0.5, 0.65, 0.8]\n"
        '[targets]\nlayout = "fixed"\n'
        f'[[conditions]]\nenvironment = "{args.condition}"\nactors = ["{args.actor}"]\n'
        f"targets = {targets}\n"
    )
    results = out / "results"
    report = bodygen.run(str(experiment), recordings, results, models=models, resume=True)
    print(f"run: {report['computed']} trials computed, {report['skipped']} already done, "
          f"{report['seconds']:.0f} s")
    print(report["trend"])
    tables = bodygen.read_results(results)

    # 3. Observers who answer as the generator would.
    answers, truth = out / "answers.csv", out / "truth.csv"
    bodygen.cli("observers", "--experiment", str(experiment), "--results", str(results),
                "--subjects", str(args.subjects), "--mix", f"{args.generator}:1",
                "--seed", str(args.seed), "--out", str(answers), "--truth", str(truth))

    # 4. Fit, compare, plot.
    fit = bodygen.fit(results, answers, truth=truth, out=out / "fit", bootstrap=200, seed=args.seed)
    ranking = fit.compare()
    print("ArviZ model comparison (PSIS-LOO over every answer):")
    print(ranking[["rank", "elpd_loo", "se", "elpd_diff", "dse", "weight"]].to_string())
    first = ranking.index[0]
    print(f"the generating model is {args.generator}; ranked first: {first}"
          f" ({'recovered' if first == args.generator else 'NOT recovered'})")

    summary = tables["summary"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for model, rows in summary.groupby("model"):
        ax1.plot(rows.stop, rows.accuracy, marker="o", label=model)
    chance = summary.chance.iloc[0]
    ax1.axhline(chance, color="grey", linestyle=":", label="chance")
    ax1.set(xlabel="stop (fraction of the reach)", ylabel="accuracy (argmax is the true target)",
            title=f"{args.condition}, {args.actor}: {len(targets)} trials", ylim=(0, 1))
    ax1.legend()
    order = ranking.sort_values("elpd_loo")
    ax2.errorbar(order.elpd_loo, np.arange(len(order)), xerr=order.se, fmt="o")
    ax2.set_yticks(np.arange(len(order)), order.index)
    ax2.set(xlabel="elpd (PSIS-LOO), ± SE", title=f"observers answer as {args.generator}")
    fig.tight_layout()
    figure = out / "experiment1.png"
    fig.savefig(figure, dpi=120)
    print(f"figure: {figure}; tables: {results}, {out / 'fit'}")


if __name__ == "__main__":
    main()
