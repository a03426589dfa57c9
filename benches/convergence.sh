#!/usr/bin/env bash
# Where does BodyGen's seed agreement level off as its planner gets more
# compute? For each setting (a line of [models] entries), benches/seeds.sh
# runs Experiment 1 (or one condition) with bodygen_seed 1 and 2; the rows of
# every `bodygen agreement` table are gathered into one CSV with the setting
# and its rollouts per window and goal (K samples × R runs × MPPI iterations).
#
#   benches/convergence.sh [CONDITION] [WORK]   (defaults: obstacle, target/convergence)
# Environment: SETTINGS (one setting per line, `label|[models] entries`
# separated by `;`), TARGETS and ADAPTER as benches/seeds.sh takes them.
# One run of one setting over a condition's 36 trials takes minutes on 2
# cores with lavapipe, times its compute; a subset (TARGETS) is a quick probe.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
condition="${1:-obstacle}"
work="${2:-$root/target/convergence}"
mkdir -p "$work"
cargo build --release --manifest-path "$root/Cargo.toml"
# A copy: the runs take long, and a rebuild must not change the binary under them.
cp "$root/target/release/bodygen" "$work/bodygen"
default_settings='k64-absolute|bodygen_samples = 64
k64|bodygen_samples = 64; bodygen_relative_lambda = 1.0
k128|bodygen_samples = 128; bodygen_relative_lambda = 1.0
k256|bodygen_samples = 256; bodygen_relative_lambda = 1.0'
out="$work/convergence.csv"
header_written=
while IFS='|' read -r label models; do
  [ -n "$label" ] || continue
  models_lines="${models//; /$'\n'}"
  get() { sed -n "s/^$1 *= *//p" <<<"$models_lines" | tail -1; }
  samples="$(get bodygen_samples)"; samples="${samples:-64}"
  runs="$(get bodygen_runs)"; runs="${runs:-2}"
  iterations="$(get bodygen_iterations)"; iterations="${iterations:-1}"
  rollouts=$((samples * runs * iterations))
  echo "== $label: $rollouts rollouts per window and goal"
  MODELS="$models_lines" BODYGEN="$work/bodygen" \
    "$root/benches/seeds.sh" "$condition" "$work/$label" | grep -E "^seed"
  if [ -z "$header_written" ]; then
    echo "setting,rollouts_per_window_goal,$(head -1 "$work/$label/agreement.csv")" >"$out"
    header_written=1
  fi
  tail -n +2 "$work/$label/agreement.csv" | grep bodygen | sed "s/^/$label,$rollouts,/" >>"$out"
done <<<"${SETTINGS:-$default_settings}"
column -s, -t <"$out"
