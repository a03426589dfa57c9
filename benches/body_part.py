"""What BodyGen's body points add to the wrist's evidence
(`bodygen_body_points`): two results folders of the same trials and seed,
one comparing the wrist alone and one with the points. Per whole window,
the points' part of each goal's mean DTW is taken as sqrt(total^2 -
wrist^2) (approximate: the two warps may differ); printed are the true
goal's part (median over the windows, m) and how often the true goal has
the smallest part of all goals, beside how often it has the smallest
wrist distance (chance: one over the goals shown).

    python3 benches/body_part.py WRIST/ WITH_POINTS/ [Q]   (Q: window length, default 10)
"""

import csv
import statistics
import sys
from collections import defaultdict


def evidence(folder, q):
    """(trial, true target, window start, goal) -> mean DTW, whole windows of length q."""
    rows = {}
    with open(f"{folder}/evidence.csv") as f:
        for r in csv.DictReader(f):
            if r["q"] == q and r["window_frames"] == q:
                key = (r["trial"], int(r["target"]), int(r["window_start"]), int(r["goal"]))
                rows[key] = float(r["mean_dtw"])
    if not rows:
        sys.exit(f"{folder}/evidence.csv: no whole windows of q = {q}")
    return rows


def main(wrist_folder, points_folder, q):
    wrist, total = evidence(wrist_folder, q), evidence(points_folder, q)
    windows = defaultdict(dict)
    for key, t in total.items():
        if key in wrist:
            w = wrist[key]
            windows[key[:3]][key[3]] = (w, max(t * t - w * w, 0.0) ** 0.5)
    parts, by_points, by_wrist = [], 0, 0
    used = [(k, g) for k, g in windows.items() if k[1] in g and len(g) > 1]
    if not used:
        sys.exit("no window of the same trials and goals in both folders")
    for (_, target, _), goals in used:
        parts.append(goals[target][1])
        by_points += min(goals, key=lambda g: goals[g][1]) == target
        by_wrist += min(goals, key=lambda g: goals[g][0]) == target
    n = len(used)
    print(
        f"{n} windows: the true goal's part {statistics.median(parts):.3f} m (median); "
        f"its part the smallest in {by_points / n:.2f} of them, its wrist distance in {by_wrist / n:.2f}"
    )


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], sys.argv[3] if len(sys.argv) == 4 else "10")
