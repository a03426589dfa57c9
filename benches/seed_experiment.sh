#!/usr/bin/env bash
# Prints Experiment 1 (or one condition of it) as an experiment file with
# BodyGen's seed SEED: what benches/seeds.sh and benches/convergence.sh run
# once per seed.
#
#   benches/seed_experiment.sh CONDITION SEED    CONDITION: standing, sitting,
#                                                obstacle or all
# Environment: TARGETS (the recorded targets of each condition, e.g. "1, 3, 5";
# all 18 when unset), MODELS (extra lines for the [models] table).
set -euo pipefail
condition="$1"
seed="$2"
echo 'name = "exp1"'
echo 'description = "Experiment 1, run once per BodyGen seed"'
echo 'stops = [0.2, 0.35, 0.5, 0.65, 0.8]'
echo '[targets]'
echo 'layout = "fixed"'
for env in standing sitting obstacle; do
  if [ "$condition" = all ] || [ "$condition" = "$env" ]; then
    echo '[[conditions]]'
    echo "environment = \"$env\""
    echo 'actors = ["male", "female"]'
    if [ -n "${TARGETS:-}" ]; then echo "targets = [$TARGETS]"; fi
  fi
done
echo '[models]'
echo "bodygen_seed = $seed"
echo "${MODELS:-}"
