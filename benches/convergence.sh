#!/usr/bin/env bash
# Where does BodyGen's seed agreement level off as its planner gets more
# compute? Two ways:
#
# - By default, a ladder of pooled runs: Experiment 1 (or one condition) run
#   SEEDS times at BodyGen's defaults (plus MODELS), bodygen_seed 1…SEEDS
#   (a power of two, default 8), then `bodygen pool` of disjoint groups of
#   seeds against each other: at R runs a side, SEEDS·R₀/(2R) pairs of
#   independent pools (R₀ the defaults' runs, 2); with SPLITS=all, every
#   way to choose two disjoint groups of R/R₀ seeds (28, 210 and 35 pairs of
#   eight seeds at R 2, 4 and 8); with SPLITS=draw:K, K of those ways drawn
#   at random a level (past eight seeds; benches/seed_splits.py). Each
#   level's agreement is the mean over its pairs (every pair's rows in
#   ladder-pairs.csv, named by their seeds: 1+2 v 3+4). The levels cost
#   nothing beyond the runs: fresh runs of R 2,
#   4 and 8 with two seeds each would plan 28 runs a window and goal, eight
#   seeds at R 2 plan 16, and give 4, 2 and 1 independent pairs.
# - With SETTINGS (one setting per line, `label|[models] entries` separated
#   by `;`), benches/seeds.sh runs each setting with seeds 1 and 2.
#
# Either way the rows of every `bodygen agreement` table are gathered into
# one CSV with the setting and its rollouts per window and goal (K samples ×
# R runs × MPPI iterations), and drawn.
#
#   benches/convergence.sh [CONDITION] [WORK]   (defaults: obstacle, target/convergence)
# Environment: SEEDS, SPLITS, SETTINGS, MODELS, TARGETS and ADAPTER (as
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
  case "${SPLITS:-disjoint}" in
    disjoint) ;;
    all)
      # Sixteen seeds would pool 12 870 groups of eight: draw some (draw:K).
      if [ "$seeds" -gt 8 ]; then echo "SPLITS=all: at most 8 seeds (SEEDS=$seeds); draw:K draws K splits a level" >&2; exit 2; fi ;;
    draw:[1-9]*) ;;
    *) echo "SPLITS=$SPLITS: give disjoint, all or draw:K" >&2; exit 2 ;;
  esac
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
  declare -A pooled=()
  # side SEED...: sets `folder` to the seed's folder, or to the pool of the
  # seeds (pool-FIRST-LAST where they run on, else pool-S1_S2_…), made once a
  # ladder. Not echoed: a subshell would forget which pools are made.
  side() {
    if [ "$#" -eq 1 ]; then folder="$work/seed$1"; return; fi
    local name folders=() s
    if [ $(( $# - 1 )) -eq $(( ${!#} - $1 )) ]; then name="pool-$1-${!#}"; else name="pool-$(IFS=_; echo "$*")"; fi
    folder="$work/$name"
    if [ -z "${pooled[$name]:-}" ]; then
      for s in "$@"; do folders+=("$work/seed$s"); done
      rm -rf "$folder"
      "$bodygen" pool --out "$folder" "${folders[@]}" 2>/dev/null
      pooled[$name]=1
    fi
  }
  group=1
  while [ "$group" -le $((seeds / 2)) ]; do
    runs=$((group * base))
    rollouts=$((samples * runs * iterations))
    # Disjoint groups of `group` seeds a side: by default consecutive ones
    # (1…g against g+1…2g, and so on: independent pairs); with SPLITS=all
    # every way to choose two disjoint groups, whose mean is the level's
    # agreement with less of the luck of which seeds met (draw:K, K of them).
    mapfile -t splits < <(python3 "$root/benches/seed_splits.py" "$seeds" "$group" "${SPLITS:-disjoint}")
    if [ "${#splits[@]}" -eq 0 ]; then echo "no pairs of $group seeds a side" >&2; exit 1; fi
    echo "== R $runs a side: $rollouts rollouts per window and goal, ${#splits[@]} pair(s)"
    for split in "${splits[@]}"; do
      pair="${split// /+}"; pair="${pair//+|+/ v }" # seeds 1 2 | 3 4 → 1+2 v 3+4
      # shellcheck disable=SC2086 # the seeds are words
      side ${split% |*}; a="$folder"
      # shellcheck disable=SC2086
      side ${split#*| }; b="$folder"
      "$bodygen" agreement "$a" "$b" --out "$work/agreement.csv" 2>/dev/null
      [ -f "$pairs" ] || echo "setting,rollouts_per_window_goal,pair,$(head -1 "$work/agreement.csv")" >"$pairs"
      tail -n +2 "$work/agreement.csv" | grep bodygen | sed "s/^/R$runs,$rollouts,$pair,/" >>"$pairs"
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
