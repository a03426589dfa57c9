#!/usr/bin/env python3
"""BodyGen against each heuristic with one temperature per stop: what
`calibrated-versus.csv` compares, but with each model's posterior tempered
(p' ∝ p^τ) by the τ its *other* trials at the same stop and condition favour
(the greatest mean ln P(true target); five folds, trial i of the condition in
fold i mod 5) rather than one τ per model over every stop. A diagnostic,
not the tool's measure: a model's temperature is one of its parameters, and
the paper fits one β per subject over all stops. It asks whether a model's
early stops are flat because its evidence is weak there or because the one
τ that suits the later stops, whose evidence sums more windows, leaves the
early ones too soft.

    python3 benches/stop_temperature.py RESULTS/ [--one]

--one fits one τ per model over the condition's stops instead, for a side
by side comparison (the tool fits one over every condition as well).

Prints, per condition and stop (35, 50 and 65 %), BodyGen's mean P(true
target) at its τ and its margin over each heuristic with the 95 % paired
bootstrap interval over trials (4000 resamples).
"""
import sys

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

FOLDS = 5
STOPS = (0.35, 0.5, 0.65)


def log_p_true(table: np.ndarray, truth: np.ndarray, tau: float) -> np.ndarray:
    """ln P(true target) of each row of `table` (posteriors over the shown
    targets) tempered by `tau`."""
    logs = tau * np.log(np.maximum(table, 1e-300))
    logs -= logs.max(axis=1, keepdims=True)
    norm = np.log(np.exp(logs).sum(axis=1))
    return logs[np.arange(len(truth)), truth] - norm


def fitted_tau(table: np.ndarray, truth: np.ndarray) -> float:
    best = minimize_scalar(lambda lt: -log_p_true(table, truth, np.exp(lt)).mean(),
                           bounds=(np.log(1e-3), np.log(1e3)), method="bounded")
    return float(np.exp(best.x))


def main(folder: str, one: bool) -> None:
    p = pd.read_csv(f"{folder}/posteriors.csv")
    p["model"] = p.model.where(~p.model.str.startswith("bodygen"), "bodygen")
    rng = np.random.default_rng(0)
    for env, by_env in p.groupby("environment", sort=True):
        trials = sorted(by_env.trial.unique())
        fold = {t: i % FOLDS for i, t in enumerate(trials)}
        tables = {}  # (model, stop) -> (trials × targets posteriors, true index)
        for (model, stop), d in by_env.groupby(["model", "stop"]):
            wide = d.pivot(index="trial", columns="shown_target", values="probability").loc[trials]
            truth = d.groupby("trial").target.first().loc[trials]
            index = np.array([list(wide.columns).index(t) for t in truth])
            tables[(model, stop)] = (wide.to_numpy(), index)
        models = sorted({m for m, _ in tables})
        folds = np.array([fold[t] for t in trials])
        for stop in STOPS:
            scores = {}
            for model in models:
                pool = sorted({s for m, s in tables if m == model}) if one else [stop]
                table, truth = tables[(model, stop)]
                p_true = np.empty(len(trials))
                for k in range(FOLDS):
                    rows = folds != k
                    train = [tables[(model, s)] for s in pool]
                    tau = fitted_tau(np.vstack([t[rows] for t, _ in train]),
                                     np.concatenate([i[rows] for _, i in train]))
                    p_true[~rows] = np.exp(log_p_true(table[~rows], truth[~rows], tau))
                scores[model] = p_true
            line = [f"{env} {stop:.2f} BodyGen {scores['bodygen'].mean():.3f}"]
            for model in models:
                if model == "bodygen":
                    continue
                diff = scores["bodygen"] - scores[model]
                boot = [diff[rng.integers(0, len(diff), len(diff))].mean() for _ in range(4000)]
                low, high = np.percentile(boot, [2.5, 97.5])
                line.append(f"− {model} {diff.mean():+.3f} [{low:+.3f}, {high:+.3f}]")
            print(" | ".join(line), flush=True)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--one"]
    if len(args) != 1:
        sys.exit(__doc__)
    main(args[0], "--one" in sys.argv[1:])
