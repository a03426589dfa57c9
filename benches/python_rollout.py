"""`bodygen.rollout` (the Python package) beside `bodygen bench` on the same
adapter, same batch, interleaved: 4096 rollouts × 100 steps of the male
actor in the standing scene, contacts on, five rounds, medians.

Three measurements per round:
- `bodygen.rollout(scene, start, control)`: given controls, each rollout its
  own (uploaded with the batch), final states and wrist paths read back;
  and with `wrists=False`, the final states and costs only.
- `bodygen bench --backend gpu --given-controls`: the same work from Rust
  (the library's `batch::Runner`): what the binding adds is the difference.
- `bodygen bench --backend gpu`: the kernel's noisy rollouts about one
  nominal (every rollout reads the same controls, nothing but costs read
  back), the throughput figure quoted elsewhere.

    pip install ./python && cargo build --release
    python3 benches/python_rollout.py [target/release/bodygen]
"""

import json
import subprocess
import sys
import time

import numpy as np

import bodygen

ROLLOUTS, HORIZON, ROUNDS = 4096, 100, 5


def bench(binary, *flags):
    out = subprocess.run(
        [binary, "bench", "--backend", "gpu", "--rollouts", str(ROLLOUTS), "--horizon", str(HORIZON), "--json", *flags],
        capture_output=True, text=True, check=True,
    )
    return json.loads(out.stdout)["steps_per_second"]


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/bodygen"
    scene = bodygen.Scene("standing", "male")
    m = scene.model
    print("adapter:", bodygen.adapter())
    rng = np.random.default_rng(1)
    lo, hi = np.where(np.isfinite(m.ctrlrange), m.ctrlrange, [-1.0, 1.0]).T
    control = lo + (hi - lo) * rng.random((ROLLOUTS, HORIZON, m.nu))
    start = np.tile(m.initial_state, (ROLLOUTS, 1))
    bodygen.rollout(scene, start, control)  # the kernel is compiled once, as bench warms up
    python, bare, given, noisy = [], [], [], []
    for _ in range(ROUNDS):
        t0 = time.perf_counter()
        bodygen.rollout(scene, start, control)
        python.append(ROLLOUTS * HORIZON / (time.perf_counter() - t0))
        t0 = time.perf_counter()
        bodygen.rollout(scene, start, control, wrists=False)
        bare.append(ROLLOUTS * HORIZON / (time.perf_counter() - t0))
        given.append(bench(binary, "--given-controls"))
        noisy.append(bench(binary))
    p, b, g, n = (float(np.median(x)) for x in (python, bare, given, noisy))
    print(f"{ROLLOUTS} x {HORIZON}, contacts on, median of {ROUNDS} interleaved rounds (steps/s):")
    print(f"  bodygen.rollout (Python)               {p:12.0f}")
    print(f"  bodygen bench --given-controls (Rust)  {g:12.0f}   Python / this = {p / g:.3f}")
    print(f"  bodygen bench (noisy, one nominal)     {n:12.0f}   Python / this = {p / n:.3f}")
    print(f"  bodygen.rollout(..., wrists=False)     {b:12.0f}   this / noisy bench = {b / n:.3f}")


if __name__ == "__main__":
    main()
