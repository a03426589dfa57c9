#!/usr/bin/env bash
# Per-frame latency of `bodygen stream` (median and 99th percentile), for the
# heuristics alone and with BodyGen's windows planned on the device, on a
# synthetic reach replayed at its recorded frame rate (29.97 fps), as a
# camera would deliver it. Prints the figures `bodygen stream` reports.
#
#   benches/stream.sh [WORK]        (default target/stream-bench)
# Environment: ADAPTER (a substring of the adapter's name), TARGET (5).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$root/target/stream-bench}"
target="${TARGET:-5}"
mkdir -p "$work"
cargo build --release --manifest-path "$root/Cargo.toml"
bodygen="$root/target/release/bodygen"
"$bodygen" synth --scene standing --actor male --target "$target" --out "$work/reach" >/dev/null
rec="$(ls -d "$work"/reach/*.csv | head -1)"
adapter=()
if [ -n "${ADAPTER:-}" ]; then adapter=(--adapter "$ADAPTER"); fi
echo "== heuristics (distance, linh, paramh), frames at their recorded times"
"$bodygen" stream --replay "$rec" --realtime --models distance,linh,paramh \
  --stats "$work/heuristics.json" >"$work/heuristics.jsonl"
echo "== heuristics and BodyGen (default settings), frames at their recorded times"
"$bodygen" stream --replay "$rec" --realtime --models distance,linh,paramh,bodygen "${adapter[@]}" \
  --stats "$work/bodygen.json" >"$work/bodygen.jsonl"
echo "== heuristics and BodyGen, every frame waiting for its windows (--sync), as fast as they go"
"$bodygen" stream --replay "$rec" --sync --models distance,linh,paramh,bodygen "${adapter[@]}" \
  --stats "$work/sync.json" >"$work/sync.jsonl"
echo
for f in heuristics bodygen sync; do echo "$f: $(cat "$work/$f.json")"; done
