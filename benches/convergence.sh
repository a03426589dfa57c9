#!/usr/bin/env bash
# Where does BodyGen's seed agreement level off as its planner gets more
# compute? Two ways:
#
# - By default, a ladder of pooled runs: Experiment 1 (or one condition) run
#   SEEDS times at BodyGen's defaults (plus MODELS), bodygen_seed 1…SEEDS
#   (a power of two, default 8), then `bodygen pool` of disjoint groups of
#   seeds against each other: at R runs a side, SEEDS·R₀/(2R) pairs of
#   independent pools (R₀ the defaults' runs, 2). Each level's agreement is
#   the mean over its pairs (every pair's rows in ladder-pairs.csv). The
#   levels cost nothing beyond the runs: fresh runs of R 2, 4 and 8 with two
#   seeds each would plan 28 runs a window and goal, eight seeds at R 2 plan
#   16, and give 4, 2 and 1 pairs.
# - With SETTINGS (one setting per line, `label|[models] entries` separated
#   by `;`), benches/seeds.sh runs each setting with seeds 1 and 2.
#
# Either way the rows of every `bodygen agreement` table are gathered into
# one CSV with the setting and its rollouts per window and goal (K samples ×
# R runs × MPPI iterations), and drawn.
#
#   benches/convergence.sh [CONDITION] [WORK]   (defaults: obstacle, target/convergence)
# Environment: SEEDS, SETTINGS, MODELS, TARGETS and ADAPTER (as
# benches/seeds.sh takes them), BODYGEN (a binary to run instead of a build).
# One run over a condition's 36 trials at the defaults takes 10-20 minutes
# on 2 cores with lavapipe; a subset (TARGETS) is a quick probe. The seeds'
# runs resume where a stopped ladder left them.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
condition="${1:-obstacle}"
work="${2:-$root/target/convergence}"
mkdir -p "$work"
if [ -n "${BODYGEN:-}" ]; then
  cp "$BODYGEN" "$work/bodygen"
else
  cargo build --release --manifest-path "$root/Cargo.toml"
  # A copy: the runs take long, and a rebuild must not change the binary under them.
  cp "$root/target/release/bodygen" "$work/bodygen"
fi
bodygen="$work/bodygen"
out="$work/convergence.csv"
if [ -z "${SETTINGS:-}" ]; then
  seeds="${SEEDS:-8}"
  if [ "$seeds" -lt 2 ] || [ $((seeds & (seeds - 1))) -ne 0 ]; then
    echo "SEEDS=$seeds: give a power of two, at least 2" >&2
    exit 2
  fi
  adapter=()
  if [ -n "${ADAPTER:-}" ]; then adapter=(--adapter "$ADAPTER"); fi
  "$bodygen" synth --experiment exp1 --out "$work/stimuli" >/dev/null
  for seed in $(seq 1 "$seeds"); do
    toml="$work/seed$seed.toml"
    "$root/benches/seed_experiment.sh" "$condition" "$seed" >"$toml"
    start=$(date +%s)
    "$bodygen" run --experiment "$toml" --recordings "$work/stimuli" --out "$work/seed$seed" \
      --resume "${adapter[@]}" 2>"$work/seed$seed.log"
    echo "seed $seed: $(( $(date +%s) - start )) s"
  done
  models_lines="${MODELS:-}"
  get() { sed -n "s/^$1 *= *//p" <<<"$models_lines" | tail -1; }
  samples="$(get bodygen_samples)"; samples="${samples:-64}"
  base="$(get bodygen_runs)"; base="${base:-2}"
  iterations="$(get bodygen_iterations)"; iterations="${iterations:-2}"
  pairs="$work/ladder-pairs.csv"
  rm -f "$pairs"
  group=1
  while [ "$group" -le $((seeds / 2)) ]; do
    runs=$((group * base))
    rollouts=$((samples * runs * iterations))
    echo "== R $runs a side: $rollouts rollouts per window and goal, $((seeds / group / 2)) pair(s)"
    side() { # side INDEX: the folder of seeds INDEX·group+1 … (INDEX+1)·group, pooled if more than one
      local first=$(( $1 * group + 1 )) last=$(( ($1 + 1) * group ))
      if [ "$group" -eq 1 ]; then echo "$work/seed$first"; return; fi
      local dir="$work/pool-$first-$last" folders=()
      for s in $(seq "$first" "$last"); do folders+=("$work/seed$s"); done
      rm -rf "$dir"
      "$bodygen" pool --out "$dir" "${folders[@]}" 2>/dev/null
      echo "$dir"
    }
    for pair in $(seq 0 $((seeds / group / 2 - 1))); do
      a="$(side $((2 * pair)))"
      b="$(side $((2 * pair + 1)))"
      "$bodygen" agreement "$a" "$b" --out "$work/agreement.csv" 2>/dev/null
      [ -f "$pairs" ] || echo "setting,rollouts_per_window_goal,pair,$(head -1 "$work/agreement.csv")" >"$pairs"
      tail -n +2 "$work/agreement.csv" | grep bodygen | sed "s/^/R$runs,$rollouts,$((pair + 1)),/" >>"$pairs"
    done
    group=$((group * 2))
  done
  # Each level's mean over its pairs, in the CSV the picture reads.
  python3 - "$pairs" "$out" <<'PY'
import csv, sys
from collections import defaultdict
rows = list(csv.DictReader(open(sys.argv[1])))
keys = ["setting", "rollouts_per_window_goal", "environment", "stop", "model"]
groups = defaultdict(list)
for r in rows:
    groups[tuple(r[k] for k in keys)].append(r)
with open(sys.argv[2], "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(keys + ["pairs", "trials", "same_argmax", "log_posterior_r", "mean_total_variation"])
    for key, rs in groups.items():
        mean = lambda c: sum(float(r[c]) for r in rs) / len(rs)
        w.writerow(list(key) + [len(rs), rs[0]["trials"]] + [f"{mean(c):.4f}" for c in ("same_argmax", "log_posterior_r", "mean_total_variation")])
PY
  column -s, -t <"$out"
  python3 "$root/benches/convergence_plot.py" "$out" "$work/convergence.svg" ||
    echo "no picture: benches/convergence_plot.py needs matplotlib (pip install matplotlib)"
  exit 0
fi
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
  MODELS="$models_lines" BODYGEN="$bodygen" \
    "$root/benches/seeds.sh" "$condition" "$work/$label" | grep -E "^seed"
  if [ -z "$header_written" ]; then
    echo "setting,rollouts_per_window_goal,$(head -1 "$work/$label/agreement.csv")" >"$out"
    header_written=1
  fi
  tail -n +2 "$work/$label/agreement.csv" | grep bodygen | sed "s/^/$label,$rollouts,/" >>"$out"
done <<<"$SETTINGS"
column -s, -t <"$out"
# The picture (matplotlib, where it is installed).
python3 "$root/benches/convergence_plot.py" "$out" "$work/convergence.svg" ||
  echo "no picture: benches/convergence_plot.py needs matplotlib (pip install matplotlib)"
