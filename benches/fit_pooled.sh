#!/usr/bin/env bash
# Does the fit find BodyGen's β3 in evidence re-planned with other seeds once
# both draws are converged? Synthetic observers answer from one side's
# evidence over every condition given, the fit reads the other side's:
# at R 2 a side (the runs of seeds 1 and 2) and at R 8 (the pool of seeds
# 1-4 against that of seeds 5-8), and, for the ceiling, each side's own
# evidence. Each condition's runs come from its own ladder of
# benches/convergence.sh (SEEDS=8); `--results` reads the conditions' folders
# as one run.
#
#   benches/fit_pooled.sh OUT LADDER...   LADDER: a benches/convergence.sh
#                                         WORK folder (one condition, eight
#                                         seeds, its pools made)
# Environment: SUBJECTS (40), MIX (a quarter a model), OBSERVER_SEEDS
# ("1 2 3 4"), BOOTSTRAP (1000), BODYGEN (the binary; target/release/bodygen
# by default, not built here). Writes OUT/fit-pooled.csv, one row per level,
# evidence read and observers' seed, and prints the means. Each fit of
# Experiment 1's 108 stimuli takes 10-50 s on 2 cores. LEVELS lists the
# comparisons, `runs_a_side answered_from other_side` separated by `;`
# (default: R 2 twice, seeds 1 against 2 and 3 against 4; R 4, the pools of
# seeds 1-2 and 3-4; R 8).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
if [ $# -lt 2 ]; then
  echo "usage: benches/fit_pooled.sh OUT LADDER..." >&2
  exit 2
fi
out="$1"
shift
ladders=("$@")
bodygen="${BODYGEN:-$root/target/release/bodygen}"
subjects="${SUBJECTS:-40}"
mix="${MIX:-bodygen:0.25,paramh:0.25,linh:0.25,distance:0.25}"
observer_seeds="${OBSERVER_SEEDS:-1 2 3 4}"
mkdir -p "$out"
# A side's folders, one per condition, into the array named $1 (in this
# shell, so that a missing folder stops the script).
side() {
  local -n into="$1"
  local name="$2" l
  into=()
  for l in "${ladders[@]}"; do
    if [ ! -f "$l/$name/run.json" ]; then
      echo "$l/$name: missing (benches/convergence.sh makes the runs and the pools)" >&2
      exit 2
    fi
    into+=("$l/$name")
  done
}
csv="$out/fit-pooled.csv"
echo "runs_a_side,answered_from,reads,observer_seed,recovered_by_test,bodygen_recovered,bodygen_observers,beta3_r,log_beta3_r,q_exact" >"$csv"
IFS=';' read -r -a levels <<<"${LEVELS:-2 seed1 seed2; 2 seed3 seed4; 4 pool-1-2 pool-3-4; 8 pool-1-4 pool-5-8}"
for level in "${levels[@]}"; do
  read -r runs a b <<<"$level"
  side answered "$a"
  side other "$b"
  for s in $observer_seeds; do
    responses="$out/obs-$a-s$s.csv"
    "$bodygen" observers --experiment exp1 --results "${answered[@]}" --subjects "$subjects" \
      --mix "$mix" --seed "$s" --out "$responses" 2>/dev/null
    for reads in own other; do
      if [ "$reads" = own ]; then fitted=("${answered[@]}"); else fitted=("${other[@]}"); fi
      fit="$out/fit-$a-$reads-s$s"
      "$bodygen" fit --results "${fitted[@]}" --responses "$responses" \
        --truth "${responses%.csv}.truth.csv" --bootstrap "${BOOTSTRAP:-1000}" --out "$fit" 2>/dev/null
      recovered=$(sed -n 2p "$fit/recovery-rates.csv" | cut -d, -f2)
      read -r found observers < <(awk -F, 'NR > 1 && $2 == "bodygen" { n++; if ($3 == "bodygen") k++ }
        END { print k + 0, n + 0 }' "$fit/recovery.csv")
      params=$(awk -F, '$1 == "bodygen" { print $4 "," $5 "," $8 }' "$fit/parameters.csv")
      echo "$runs,$a,$reads,$s,$recovered,$found,$observers,$params" >>"$csv"
    done
  done
done
column -s, -t "$csv"
echo
echo "means over the observers' seeds:"
awk -F, 'NR > 1 { k = $1 " " $2 " " $3; n[k]++; rec[k] += $5; found[k] += $6; obs[k] += $7; r[k] += $8
    if (!(k in lo) || $8 < lo[k]) lo[k] = $8; if (!(k in hi) || $8 > hi[k]) hi[k] = $8 }
  END { for (k in n) { split(k, f, " ")
          printf "R %s (observers answer from %s), the fit reads the %s evidence: recovered %.3f, BodyGen observers %d of %d, r(beta3) %.2f (%.2f-%.2f)\n",
            f[1], f[2], f[3], rec[k] / n[k], found[k], obs[k], r[k] / n[k], lo[k], hi[k] } }' "$csv" | sort
