#!/usr/bin/env bash
# The planner's neutral-start reaches: `bodygen plan` to all 18 targets in
# each scene for each actor, with its defaults (five runs per target, two
# MPPI iterations per control), executed for 2.0 s (3.2 s seated), then
# benches/reaches.py's table of them: closest approaches, the least slack to
# the end of Experiment 1's trial of the same target, and (over the panel)
# paths through and over it. About 36 min on 2 cores with lavapipe.
#
#   benches/reaches.sh [WORK]        (default target/reaches)
# Environment: ADAPTER (a substring of the adapter's name), EXTRA (more
# `bodygen plan` flags, e.g. "--iterations 1 --restarts 3").
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$root/target/reaches}"
mkdir -p "$work"
cargo build --release --manifest-path "$root/Cargo.toml"
bodygen="$root/target/release/bodygen"
adapter=()
if [ -n "${ADAPTER:-}" ]; then adapter=(--adapter "$ADAPTER"); fi
# The trials' durations: Experiment 1's stimulus set (its manifest).
"$bodygen" synth --experiment exp1 --out "$work/exp1" >/dev/null
cp "$work/exp1/manifest.csv" "$work/manifest.csv"
for scene in standing obstacle sitting; do
  executed=100
  if [ "$scene" = sitting ]; then executed=160; fi
  for actor in male female; do
    echo "== $scene, $actor"
    # shellcheck disable=SC2086 # EXTRA is a list of flags
    "$bodygen" plan --scene "$scene" --actor "$actor" --executed "$executed" \
      "${adapter[@]}" ${EXTRA:-} --out "$work/$scene-$actor.csv" 2>"$work/$scene-$actor.log"
    grep -E "^(no wrist path|warning)" "$work/$scene-$actor.log" || true
  done
done
echo
python3 "$root/benches/reaches.py" "$work"
