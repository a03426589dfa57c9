#!/usr/bin/env bash
# The figures of a machine with a GPU, from the bodygen binary alone (no
# cargo, no package registries, no Python): the adapters wgpu finds, the
# rollout kernel's throughput over batch sizes with and without contacts in
# the Obstacle scene (the male actor), with its counted GFLOP/s and their
# share of the adapter's measured peak, one whole trial's BodyGen evidence,
# and a slice of Experiment 1, all written as one JSON file.
#
#   benches/device.sh [OUT_DIR]        default target/device
#
# Environment:
#   BODYGEN       the binary (default target/release/bodygen; build it with
#                 `cargo build --release` on a machine that has the registries,
#                 then carry it: it holds the scenes, experiments and values)
#   ADAPTER       a substring of the adapter's name (default: the best one)
#   MAX_ROLLOUTS  the sweep's largest batch (default: the binary's choice,
#                 65536 on a software adapter, 1048576 on a GPU)
#   SLICE         which of Experiment 1's conditions to run (default obstacle)
#   SLICE_TARGETS the targets of the slice (default all 18: 36 trials, both
#                 actors); e.g. "1, 8, 15" for a quick check on lavapipe
#   SKIP_SLICE=1  leave the slice out
#
# On lavapipe (2 cores) with SLICE_TARGETS="1, 8, 15": about 6 minutes.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/target/device}"
bodygen="${BODYGEN:-$root/target/release/bodygen}"
slice="${SLICE:-obstacle}"
mkdir -p "$out"
if [ ! -x "$bodygen" ]; then
  echo "device.sh: no bodygen binary at $bodygen (build it with cargo build --release, or set BODYGEN)" >&2
  exit 1
fi
adapter=()
if [ -n "${ADAPTER:-}" ]; then adapter=(--adapter "$ADAPTER"); fi
max=()
if [ -n "${MAX_ROLLOUTS:-}" ]; then max=(--max-rollouts "$MAX_ROLLOUTS"); fi
seconds() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", b - a }'; }

echo "== adapters"
"$bodygen" adapters | tee "$out/adapters.txt"

echo "== sweep, Obstacle scene, contacts on and off"
for contacts in on off; do
  flags=()
  if [ "$contacts" = off ]; then flags=(--no-contacts); fi
  "$bodygen" bench --backend gpu --scene obstacle --actor male --sweep --json --peak \
    "${adapter[@]}" "${max[@]}" "${flags[@]}" | tee "$out/sweep-$contacts.jsonl"
done

echo "== one trial's evidence: BodyGen on a standing reach (target 10), every stop"
"$bodygen" synth --scene standing --actor male --target 10 --seed 1 --out "$out/trial" >/dev/null
t0=$(seconds)
"$bodygen" infer --scene standing --actor male --recording "$out/trial/standing-male-t10.csv" \
  --models bodygen,distance,linh,paramh --out "$out/trial/posteriors.csv"
trial_seconds=$(elapsed "$t0" "$(seconds)")
echo "trial: $trial_seconds s"

slice_json='null'
if [ "${SKIP_SLICE:-0}" != 1 ]; then
  echo "== a slice of Experiment 1: $slice${SLICE_TARGETS:+, targets $SLICE_TARGETS}"
  toml="$out/slice.toml"
  {
    echo "name = \"exp1-$slice\""
    echo "description = \"Experiment 1, the $slice condition\""
    echo 'stops = [0.2, 0.35, 0.5, 0.65, 0.8]'
    echo '[targets]'
    echo 'layout = "fixed"'
    echo '[[conditions]]'
    echo "environment = \"$slice\""
    echo 'actors = ["male", "female"]'
    if [ -n "${SLICE_TARGETS:-}" ]; then echo "targets = [$SLICE_TARGETS]"; fi
  } >"$toml"
  trials=()
  for actor in male female; do
    for t in $(seq 1 18); do
      if [ -z "${SLICE_TARGETS:-}" ] || echo ", $SLICE_TARGETS," | tr -d ' ' | grep -q ",$t,"; then
        trials+=("$slice-$actor-t$(printf %02d "$t")")
      fi
    done
  done
  rm -rf "$out/slice-recordings" "$out/slice-results"
  "$bodygen" synth --experiment exp1 --trials "$(IFS=,; echo "${trials[*]}")" --out "$out/slice-recordings" >/dev/null
  t0=$(seconds)
  "$bodygen" run --experiment "$toml" --recordings "$out/slice-recordings" --out "$out/slice-results" "${adapter[@]}"
  slice_seconds=$(elapsed "$t0" "$(seconds)")
  slice_json="{\"condition\": \"$slice\", \"trials\": ${#trials[@]}, \"seconds\": $slice_seconds}"
  echo "slice: ${#trials[@]} trials in $slice_seconds s"
fi

# One JSON file with everything: the sweeps as arrays of bench's lines.
jsonl_array() { printf '['; paste -sd, "$1"; printf ']'; }
{
  printf '{\n'
  printf '  "date": "%s",\n' "$(date -u +%Y-%m-%dT%H:%M:%SZ)"
  printf '  "binary": "%s",\n' "$("$bodygen" --version)"
  printf '  "adapter": "%s",\n' "$(head -1 "$out/adapters.txt" | sed 's/^\* //; s/"/\\"/g')"
  printf '  "sweep_contacts_on": %s,\n' "$(jsonl_array "$out/sweep-on.jsonl")"
  printf '  "sweep_contacts_off": %s,\n' "$(jsonl_array "$out/sweep-off.jsonl")"
  printf '  "trial_evidence_seconds": %s,\n' "$trial_seconds"
  printf '  "experiment1_slice": %s\n' "$slice_json"
  printf '}\n'
} >"$out/device.json"
echo "wrote $out/device.json"
