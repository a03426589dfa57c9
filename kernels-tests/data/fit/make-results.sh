#!/usr/bin/env bash
# Makes the results the fitting tests read (kernels-tests/data/fit/results):
# synthetic recordings of Experiment 1, then `bodygen run` over the fixture's
# experiment with all four models. Only run.json and trials/ are kept (the
# tables and figures are derived from them). About 4–6 minutes on 2 cores (lavapipe).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../../.."
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
if [ -z "${BODYGEN:-}" ]; then cargo build --release --manifest-path "$root/Cargo.toml"; fi
bodygen="${BODYGEN:-$root/target/release/bodygen}"
"$bodygen" synth --experiment exp1 --out "$tmp/recordings"
"$bodygen" run --experiment "$here/experiment.toml" --recordings "$tmp/recordings" --out "$tmp/results"
rm -rf "$here/results"
mkdir -p "$here/results"
cp -r "$tmp/results/run.json" "$tmp/results/trials" "$here/results/"
