#!/usr/bin/env bash
# Does BodyGen's answer belong to the model or to the planner's seed? Runs
# Experiment 1 (or one condition of it) twice, with bodygen_seed 1 and 2 and
# every other setting the same, then `bodygen agreement` on the two results
# folders: per condition × stop × model the share of trials with the same
# most probable target, r of the log-posteriors and the mean total-variation
# distance (the heuristics draw nothing, so they agree perfectly).
#
#   benches/seeds.sh [CONDITION] [WORK]     CONDITION: standing, sitting,
#                                           obstacle or all (default all);
#                                           WORK default target/seeds
# Environment: ADAPTER (a substring of the adapter's name), MODELS (extra
# lines for the experiment's [models] table, e.g. "bodygen_samples = 128"),
# TARGETS (the recorded targets of each condition, e.g. "1, 3, 5": a quicker
# probe on a subset of the trials; all 18 when unset), BODYGEN (the binary
# to run, not built: a copy keeps a long run safe from rebuilds).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
condition="${1:-all}"
work="${2:-$root/target/seeds}"
mkdir -p "$work"
if [ -n "${BODYGEN:-}" ]; then
  bodygen="$BODYGEN"
else
  cargo build --release --manifest-path "$root/Cargo.toml"
  bodygen="$root/target/release/bodygen"
fi
adapter=()
if [ -n "${ADAPTER:-}" ]; then adapter=(--adapter "$ADAPTER"); fi
"$bodygen" synth --experiment exp1 --out "$work/stimuli" >/dev/null
for seed in 1 2; do
  toml="$work/exp1-seed$seed.toml"
  "$root/benches/seed_experiment.sh" "$condition" "$seed" >"$toml"
  rm -rf "$work/seed$seed"
  start=$(date +%s)
  "$bodygen" run --experiment "$toml" --recordings "$work/stimuli" \
    --out "$work/seed$seed" "${adapter[@]}" 2>"$work/seed$seed.log"
  echo "seed $seed: $(( $(date +%s) - start )) s"
done
"$bodygen" agreement "$work/seed1" "$work/seed2" --out "$work/agreement.csv"
column -s, -t <"$work/agreement.csv"
