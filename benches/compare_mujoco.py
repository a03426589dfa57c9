#!/usr/bin/env python3
"""bodygen's CPU reference against MuJoCo's `rollout`, side by side, in one run.

Runs the criterion bench `cpu_reference` (64 rollouts x 100 steps of the male
actor, contacts off, 1 and 2 threads; medians from criterion's estimates) and
then times `mujoco.rollout.rollout` on the same MJCF with the same batch shape,
contacts disabled, with 1 and 2 threads (median of REPEATS runs), and prints
steps per second and the ratios.

Needs: pip install mujoco numpy; a Rust toolchain. From the repository root:
  python3 benches/compare_mujoco.py
"""

import json
import statistics
import subprocess
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

ROOT = Path(__file__).resolve().parent.parent
ROLLOUTS, HORIZON, REPEATS = 64, 100, 20


def criterion_steps_per_second(threads):
    est = ROOT / f"target/criterion/cpu_reference/rollouts_{threads}thread/new/estimates.json"
    median_ns = json.loads(est.read_text())["median"]["point_estimate"]
    return ROLLOUTS * HORIZON / (median_ns * 1e-9)


def mujoco_steps_per_second(threads):
    model = mujoco.MjModel.from_xml_path(str(ROOT / "scenes/actors/male.xml"))
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    datas = [mujoco.MjData(model) for _ in range(threads)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, datas[0], state0, spec)
    initial = np.tile(state0, (ROLLOUTS, 1))
    rng = np.random.default_rng(7)
    control = rng.uniform(-1, 1, size=(ROLLOUTS, HORIZON, model.nu))
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        rollout.rollout(model, datas, initial, control, persistent_pool=True)
        times.append(time.perf_counter() - t0)
    return ROLLOUTS * HORIZON / statistics.median(times)


def main():
    subprocess.run(
        ["cargo", "bench", "--bench", "cpu_reference", "--", "rollouts"],
        cwd=ROOT, check=True, stdout=subprocess.DEVNULL,
    )
    print(f"male actor, contacts off, {ROLLOUTS} rollouts x {HORIZON} steps, timestep {0.002} s, mujoco {mujoco.__version__}")
    print(f"{'threads':>7} {'bodygen cpu steps/s':>20} {'mujoco steps/s':>16} {'bodygen/mujoco':>15}")
    for threads in (1, 2):
        ours = criterion_steps_per_second(threads)
        theirs = mujoco_steps_per_second(threads)
        print(f"{threads:>7} {ours:>20.0f} {theirs:>16.0f} {ours / theirs:>15.2f}")


if __name__ == "__main__":
    main()
