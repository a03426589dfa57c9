#!/usr/bin/env bash
# The fitting bench at full scale: Experiment 1 (108 stimuli: 3 conditions ×
# 2 actors × 18 targets) with all four models (a small BodyGen: K = 32, one
# run, q 8, 10 and 12, benches/fit-exp1.toml), 30 synthetic observers of the
# default mix answering every stimulus once, then `bodygen fit` with the
# truth: model recovery, parameter recovery, and how long each part takes.
#
# The observers answer from BodyGen's evidence planned with one seed
# (bodygen_seed 1) and the fit reads evidence re-planned with another (2): a
# BodyGen observer is then recovered only if BodyGen's evidence is the
# model's, not the draw's (with one draw for both, the fit finds the very
# numbers the observers answered from). REPLAN=0 fits the observers' own
# evidence, as before.
#
#   benches/fit.sh [WORK]     WORK: a folder kept between runs (default
#                             target/fit-bench); its results are reused, so
#                             only the first run pays for the two
#                             `bodygen run`s (7–10 minutes each on 2 cores,
#                             lavapipe).
# Environment: SUBJECTS (30), SEED (1), MIX (the observers' default), REPLAN (1),
# BODYGEN (the binary to run, not built: a copy keeps a long run safe from
# rebuilds).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$root/target/fit-bench}"
subjects="${SUBJECTS:-30}"
seed="${SEED:-1}"
mix="${MIX:-bodygen:0.4,paramh:0.3,linh:0.2,distance:0.1}"
mkdir -p "$work"
if [ -n "${BODYGEN:-}" ]; then
  bodygen="$BODYGEN"
else
  cargo build --release --manifest-path "$root/Cargo.toml"
  bodygen="$root/target/release/bodygen"
fi
clock() { date +%s.%N; }
if [ ! -d "$work/recordings" ]; then
  "$bodygen" synth --experiment exp1 --out "$work/recordings"
fi
t0=$(clock)
"$bodygen" run --experiment "$root/benches/fit-exp1.toml" --recordings "$work/recordings" --out "$work/results" --resume
fitted="$work/results"
if [ "${REPLAN:-1}" != 0 ]; then
  # The same experiment but for the planner's seed ([models] is the file's last table).
  { cat "$root/benches/fit-exp1.toml"; echo "bodygen_seed = 2"; } >"$work/fit-exp1-replanned.toml"
  "$bodygen" run --experiment "$work/fit-exp1-replanned.toml" --recordings "$work/recordings" \
    --out "$work/results-replanned" --resume
  fitted="$work/results-replanned"
  echo "the observers answer from $work/results (bodygen_seed 1); the fit reads $fitted (bodygen_seed 2)"
fi
t1=$(clock)
"$bodygen" observers --experiment "$root/benches/fit-exp1.toml" --results "$work/results" \
  --subjects "$subjects" --mix "$mix" --seed "$seed" --out "$work/responses.csv"
t2=$(clock)
"$bodygen" fit --results "$fitted" --responses "$work/responses.csv" \
  --truth "$work/responses.truth.csv" --out "$work/fit"
t3=$(clock)
"$bodygen" report --fit "$work/fit" --out "$work/report"
echo
echo "run (or resume) $(awk "BEGIN{print $t1 - $t0}") s, observers $(awk "BEGIN{print $t2 - $t1}") s, fit $(awk "BEGIN{print $t3 - $t2}") s"
echo "recovery:"; cat "$work/fit/recovery-rates.csv"
echo "parameters:"; cat "$work/fit/parameters.csv"
echo "report: $work/report/index.html"
