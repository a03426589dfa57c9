"""The picture of benches/convergence.sh: BodyGen's seed agreement against
its compute (rollouts per window and goal, K x R x MPPI iterations), one line
per stop, for the two measures the issue bounds: the share of trials whose
most probable target is the same with both seeds, and r of the
log-posteriors over trials x targets. Dashed: the aims (80 % at the 50 % stop,
90 % at 65 and 80 %; r 0.95).

    python3 benches/convergence_plot.py convergence.csv convergence.svg [STOPS]

STOPS: the stops to draw, e.g. 0.5,0.65,0.8 (default all).

convergence.csv: the columns benches/convergence.sh writes (setting,
rollouts_per_window_goal, environment, stop, model, trials, same_argmax,
log_posterior_r, mean_total_variation); several settings at one compute are
drawn as separate points. Rows of setting `measured` (from
benches/agreement_projection.py, beside its `projected` rows) are drawn as
open markers off the lines.
"""

import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("svg")
matplotlib.rcParams["svg.fonttype"] = "none"  # text stays text: a small, diffable file
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402


def main(table: str, out: str, stops: set[float] | None) -> None:
    rows = [r for r in csv.DictReader(open(table)) if r["model"].startswith("bodygen")]
    if stops is not None:
        rows = [r for r in rows if float(r["stop"]) in stops]
    if not rows:
        sys.exit(f"{table}: no BodyGen rows")
    by_stop = defaultdict(list)
    measured = defaultdict(list)
    for r in rows:
        point = (int(r["rollouts_per_window_goal"]), float(r["same_argmax"]), float(r["log_posterior_r"]), r["setting"])
        (measured if r["setting"] == "measured" else by_stop)[(r["environment"], float(r["stop"]))].append(point)
    fig, (top, corr) = plt.subplots(1, 2, figsize=(10, 4))
    for (env, stop), points in sorted(by_stop.items()):
        points.sort()
        x = [p[0] for p in points]
        label = f"{env} {stop:.0%}"
        line = top.plot(x, [100 * p[1] for p in points], marker="o", label=label)[0]
        corr.plot(x, [p[2] for p in points], marker="o", label=label, color=line.get_color())
        for p in measured.pop((env, stop), []):
            top.plot([p[0]], [100 * p[1]], marker="s", fillstyle="none", color=line.get_color())
            corr.plot([p[0]], [p[2]], marker="s", fillstyle="none", color=line.get_color())
    top.axhline(80, color="grey", linestyle="--", linewidth=0.8)
    top.axhline(90, color="grey", linestyle="--", linewidth=0.8)
    corr.axhline(0.95, color="grey", linestyle="--", linewidth=0.8)
    if any(r["setting"] == "measured" for r in rows):
        top.set_title("lines: projected; open squares: measured", fontsize=9)
    for ax, name in ((top, "same top target, % of trials"), (corr, "r(ln P) over trials x targets")):
        ax.set_xscale("log", base=2)
        ax.set_xticks(sorted({p[0] for points in by_stop.values() for p in points}))
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        ax.set_xlabel("rollouts per window and goal (K x R x iterations)")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    trials = sorted({r["trials"] for r in rows})
    fig.suptitle(f"BodyGen's agreement between two planner seeds ({'/'.join(trials)} trials a condition)")
    corr.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], {float(s) for s in sys.argv[3].split(",")} if len(sys.argv) == 4 else None)
