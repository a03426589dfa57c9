#!/usr/bin/env python3
"""Which wrist do the models watch? Every model compares one wrist, the
active one: the wrist farthest from where it was in the first frame by the
stop (`heuristics::active_wrist`). For a stimulus set with a manifest
(`bodygen synth ... --out DIR`, whose `hand` column is the hand that
reaches), how often that rule names the other hand, per environment and
stop, read from the keypoints (IK's wrists follow them within the keypoint
noise).

    python3 benches/wrist_choice.py DIR

With `--hold-free-arm NOISE_FREE OUT`, DIR's recordings are also written to
OUT with the arm that does not reach held at its first-frame pose relative
to its shoulder (its elbow and wrist keypoints follow the shoulder; each
keypoint's noise, DIR's less NOISE_FREE's, is kept). NOISE_FREE is the same
set made again with `--noise 0` (the same seed draws the same reaches). A
diagnosis, not a stimulus: it asks what the models do once the rule can
only find the reaching hand.
"""
import argparse
import csv
import math
import os
import shutil
import statistics
from collections import defaultdict

STOPS = (0.2, 0.35, 0.5, 0.65, 0.8)


def rows(folder, name):
    with open(f"{folder}/{name}.csv") as f:
        return list(csv.DictReader(f))


def point(row, keypoint):
    return [float(row[f"{keypoint}.{a}"]) for a in "xyz"]


def other_hand(hand):
    """The keypoints' prefix of the hand that does not reach ("left" reaches: "r")."""
    return "r" if hand == "left" else "l"


def stop_frame(frames, stop):
    """As `inference::stop_frame`: the nearest frame, halves away from zero."""
    return math.floor((frames - 1) * stop + 0.5)


def wrist_travel(folder, manifest):
    """(environment, stop) -> per trial, how far (m) the reaching wrist and
    the other one lie from their first-frame positions by the stop, and
    whether the rule (the right wrist where it has gone strictly further,
    else the left) names the other one."""
    travel = defaultdict(list)
    for m in manifest:
        frames = rows(folder, m["name"])
        reaching, other = m["hand"][0], other_hand(m["hand"])
        for stop in STOPS:
            f = stop_frame(len(frames), stop)
            gone = {h: math.dist(point(frames[f], f"{h}_wrist"), point(frames[0], f"{h}_wrist")) for h in "lr"}
            named = "r" if gone["r"] > gone["l"] else "l"
            travel[(m["environment"], stop)].append((gone[reaching], gone[other], named != reaching))
    return travel


def hold_free_arm(folder, noise_free, out, manifest):
    os.makedirs(out, exist_ok=True)
    shutil.copy(f"{folder}/manifest.csv", out)
    for m in manifest:
        free = other_hand(m["hand"])
        noisy, clean = rows(folder, m["name"]), rows(noise_free, m["name"])
        if len(noisy) != len(clean):
            raise SystemExit(f"{m['name']}: {len(noisy)} frames in {folder}, {len(clean)} in {noise_free}: not the same reaches")
        for row, twin in zip(noisy, clean):
            for joint in ("elbow", "wrist"):
                for a in "xyz":
                    k, s = f"{free}_{joint}.{a}", f"{free}_shoulder.{a}"
                    held = float(twin[s]) + float(clean[0][k]) - float(clean[0][s])
                    row[k] = repr(held + float(row[k]) - float(twin[k]))
        with open(f"{out}/{m['name']}.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(noisy[0]))
            w.writeheader()
            w.writerows(noisy)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder")
    parser.add_argument("--hold-free-arm", nargs=2, metavar=("NOISE_FREE", "OUT"))
    args = parser.parse_args()
    with open(f"{args.folder}/manifest.csv") as f:
        manifest = list(csv.DictReader(f))
    print("environment,stop,trials,other_hand_farther,median_reaching_cm,median_other_cm")
    for (environment, stop), gone in sorted(wrist_travel(args.folder, manifest).items()):
        wrong = sum(g[2] for g in gone)
        median = lambda k: 100 * statistics.median(g[k] for g in gone)
        print(f"{environment},{stop},{len(gone)},{wrong},{median(0):.1f},{median(1):.1f}")
    if args.hold_free_arm:
        hold_free_arm(args.folder, *args.hold_free_arm, manifest)


if __name__ == "__main__":
    main()
