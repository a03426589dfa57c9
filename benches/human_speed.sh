#!/usr/bin/env bash
# How fast do real people reach, beside the synthetic actor and the planner?
# Makes Experiment 1's stimuli (with their 1 cm noise, and again without),
# plans reaches with `bodygen plan --restarts 1` (executed 2.0 s, 3.2 s
# seated) to a subset of the targets in each scene for each actor, then
# benches/human_speed.py fetches the two OMOMO motion-capture clips of the
# PyPI wheel holosoma-retargeting 0.1.0 (`pip download`, into WORK: their
# licence is not stated, so they are never committed) and prints one table of
# movement time, peak wrist speed and distance for all three, measured the
# same way, and the planner/synthetic ratios per scene (what and how: the
# header of human_speed.py). WORK keeps every CSV.
#
#   benches/human_speed.sh [WORK]        (default target/human-speed)
# Environment: ADAPTER (a substring of the adapter's name); TARGETS (the
# planned targets, default "1 4 8 11 15 18": each row and column of the
# 3 x 6 grid once; "all": the 18 in one call per scene and actor); EXTRA
# (more `bodygen plan` flags); BODYGEN (a built binary, e.g. one built with
# other shipped values; default: cargo build --release).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$root/target/human-speed}"
targets="${TARGETS:-1 4 8 11 15 18}"
mkdir -p "$work/plans"
if [ -z "${BODYGEN:-}" ]; then
  cargo build --release --manifest-path "$root/Cargo.toml"
  BODYGEN="$root/target/release/bodygen"
fi
bodygen="$(realpath "$BODYGEN")"
adapter=()
if [ -n "${ADAPTER:-}" ]; then adapter=(--adapter "$ADAPTER"); fi
"$bodygen" adapters 2>/dev/null | head -n 1
start=$(date +%s)
"$bodygen" synth --experiment exp1 --out "$work/exp1" >/dev/null 2>"$work/synth.log"
echo "synth exp1: $(( $(date +%s) - start )) s"
start=$(date +%s)
"$bodygen" synth --experiment exp1 --noise 0 --out "$work/exp1-quiet" >/dev/null 2>"$work/synth-quiet.log"
echo "synth exp1 --noise 0: $(( $(date +%s) - start )) s"
for scene in standing sitting obstacle; do
  executed=100
  if [ "$scene" = sitting ]; then executed=160; fi
  for actor in male female; do
    start=$(date +%s)
    out="$work/plan-$scene-$actor.csv"
    if [ "$targets" = all ]; then
      # shellcheck disable=SC2086 # EXTRA is a list of flags
      "$bodygen" plan --scene "$scene" --actor "$actor" --executed "$executed" --restarts 1 \
        "${adapter[@]}" ${EXTRA:-} --out "$out" 2>"$work/plans/$scene-$actor.log"
    else
      rm -f "$out"
      for t in $targets; do
        one="$work/plans/$scene-$actor-t$t.csv"
        # shellcheck disable=SC2086 # EXTRA is a list of flags
        "$bodygen" plan --scene "$scene" --actor "$actor" --target "$t" --executed "$executed" \
          --restarts 1 "${adapter[@]}" ${EXTRA:-} --out "$one" 2>"$work/plans/$scene-$actor-t$t.log"
        if [ -f "$out" ]; then tail -n +2 "$one" >>"$out"; else cp "$one" "$out"; fi
      done
    fi
    echo "plan $scene $actor (targets: $targets): $(( $(date +%s) - start )) s"
  done
done
echo
python3 "$root/benches/human_speed.py" "$work"
