#!/usr/bin/env bash
# The roofline figures of docs/results.md: the Obstacle scene, 4096 rollouts
# x 100 steps, contacts on and off in five interleaved pairs (medians, and
# the on/off ratio of each pair) with the kernel's counted flops per step and
# GFLOP/s, then the adapter's peak (`bench --peak`) three times.
#
#   benches/roofline.sh [BODYGEN]     default target/release/bodygen (not built)
# Environment: ADAPTER (a substring of the adapter's name). About a minute
# on 2 cores with lavapipe.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bodygen="${1:-$root/target/release/bodygen}"
adapter=()
if [ -n "${ADAPTER:-}" ]; then adapter=(--adapter "$ADAPTER"); fi
lines="$(mktemp)"
trap 'rm -f "$lines"' EXIT
for _ in 1 2 3 4 5; do
  for contacts in on off; do
    flags=()
    if [ "$contacts" = off ]; then flags=(--no-contacts); fi
    "$bodygen" bench --backend gpu --scene obstacle --rollouts 4096 --horizon 100 --json \
      "${adapter[@]}" "${flags[@]}" 2>/dev/null >>"$lines"
  done
done
for _ in 1 2 3; do
  "$bodygen" bench --backend gpu --rollouts 256 --horizon 10 --peak "${adapter[@]}" 2>&1 | grep '^peak:'
done
python3 - "$lines" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
on = [r for r in rows if r["contacts"]]
off = [r for r in rows if not r["contacts"]]
print(rows[0]["adapter"])
for name, rs in (("contacts on ", on), ("contacts off", off)):
    med = lambda k: statistics.median(r[k] for r in rs)
    print(f"{name}: {med('steps_per_second'):.0f} steps/s, "
          f"{rs[0]['flops_per_step_least']}-{rs[0]['flops_per_step_most']} flops per step, "
          f"{med('gflops_least'):.2f}-{med('gflops_most'):.2f} GFLOP/s")
ratios = [a["steps_per_second"] / b["steps_per_second"] for a, b in zip(on, off)]
print("on / off per pair:", ", ".join(f"{x:.3f}" for x in ratios), f"(median {statistics.median(ratios):.3f})")
PY
