#!/usr/bin/env bash
# The fitting bench at full scale: Experiment 1 (108 stimuli: 3 conditions ×
# 2 actors × 18 targets) with all four models at the inference defaults,
# BodyGen planned for window lengths q 8, 10 and 12 (one run a q, joined by
# `bodygen join` into the run of all three, so that the fit chooses q over a
# grid), 30 synthetic observers of the default mix answering every stimulus
# once, then `bodygen fit` with the truth: model recovery, parameter
# recovery, and how long each part takes.
#
# The observers answer from BodyGen's evidence planned with one seed
# (bodygen_seed 1) and the fit reads evidence re-planned with another (2): a
# BodyGen observer is then recovered only if BodyGen's evidence is the
# model's, not the draw's (with one draw for both, the fit finds the very
# numbers the observers answered from). REPLAN=0 fits the observers' own
# evidence and plans one seed only.
#
#   benches/fit.sh [WORK]     WORK: a folder kept between runs (default
#                             target/fit-bench): WORK/s<seed>-q<q> a run per
#                             seed and q, WORK/s<seed> their join; finished
#                             trials are reused (`--resume`), so the runs
#                             can be made over several sittings. On 2
#                             cores (lavapipe), at the clock default, q 10
#                             of one seed takes about an hour beside the
#                             other seed's (q 8 1.25 times that, q 12 0.83
#                             times): about 3.4 hours for both seeds' grids.
# Environment: SUBJECTS (30), SEED (the observers', 1), MIX (the observers'
# default), REPLAN (1), Q (the grid, "8 10 12"), BODYGEN (the binary to run,
# not built: a copy keeps a long run safe from rebuilds).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$root/target/fit-bench}"
subjects="${SUBJECTS:-30}"
seed="${SEED:-1}"
mix="${MIX:-bodygen:0.4,paramh:0.3,linh:0.2,distance:0.1}"
grid="${Q:-8 10 12}"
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
# Experiment 1 at the defaults but for BodyGen's seed and window length.
plan() { # seed → WORK/s<seed>: a run per q of the grid, joined
  local s="$1" parts=() q
  for q in $grid; do
    { cat "$root/scenes/experiments/exp1.toml"; printf '\n[models]\nbodygen_seed = %s\nbodygen_q = [%s]\n' "$s" "$q"; } \
      >"$work/s$s-q$q.toml"
    "$bodygen" run --experiment "$work/s$s-q$q.toml" --recordings "$work/recordings" \
      --out "$work/s$s-q$q" --resume
    parts+=("$work/s$s-q$q")
  done
  if [ "${#parts[@]}" -gt 1 ]; then
    "$bodygen" join --out "$work/s$s" "${parts[@]}"
  else
    rm -rf "$work/s$s" && cp -r "${parts[0]}" "$work/s$s"
  fi
}
t0=$(clock)
plan 1
fitted="$work/s1"
if [ "${REPLAN:-1}" != 0 ]; then
  plan 2
  fitted="$work/s2"
  echo "the observers answer from $work/s1 (bodygen_seed 1); the fit reads $fitted (bodygen_seed 2)"
fi
t1=$(clock)
"$bodygen" observers --experiment exp1 --results "$work/s1" \
  --subjects "$subjects" --mix "$mix" --seed "$seed" --out "$work/responses.csv"
t2=$(clock)
"$bodygen" fit --results "$fitted" --responses "$work/responses.csv" \
  --truth "$work/responses.truth.csv" --out "$work/fit"
t3=$(clock)
"$bodygen" report --fit "$work/fit" --out "$work/report"
echo
echo "runs (or resumed) and joins $(awk "BEGIN{print $t1 - $t0}") s, observers $(awk "BEGIN{print $t2 - $t1}") s, fit $(awk "BEGIN{print $t3 - $t2}") s"
echo "recovery:"; cat "$work/fit/recovery-rates.csv"
echo "parameters:"; cat "$work/fit/parameters.csv"
echo "report: $work/report/index.html"
