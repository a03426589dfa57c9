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
# One run of one setting over a condition's 36 trials takes 15-30 minutes on 2
# cores with lavapipe, times its compute; a subset (TARGETS) is a quick probe.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
condition="${1:-obstacle}"
work="${2:-$root/target/convergence}"
mkdir -p "$work"
cargo build --release --manifest-path "$root/Cargo.toml"
# A copy: the runs take long, and a rebuild must not change the binary under them.
cp "$root/target/release/bodygen" "$work/bodygen"
# A ladder of compute at BodyGen's defaults (K 64, R 2, two iterations).
default_settings='r1|bodygen_runs = 1
r2|bodygen_runs = 2
r4|bodygen_runs = 4
r8|bodygen_runs = 8'
out="$work/convergence.csv"
header_written=
while IFS='|' read -r label models; do
  [ -n "$label" ] || continue
  models_lines="${models//; /$'\n'}"
  get() { sed -n "s/^$1 *= *//p" <<<"$models_lines" | tail -1; }
  samples="$(get bodygen_samples)"; samples="${samples:-64}"
  runs="$(get bodygen_runs)"; runs="${runs:-2}"
  iterations="$(get bodygen_iterations)"; iterations="${iterations:-2}"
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
# The picture (matplotlib, where it is installed).
python3 "$root/benches/convergence_plot.py" "$out" "$work/convergence.svg" ||
  echo "no picture: benches/convergence_plot.py needs matplotlib (pip install matplotlib)"
