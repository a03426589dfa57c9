#!/usr/bin/env python3
"""bodygen's rollouts beside MuJoCo's `rollout`, measured side by side in one run.

1. The criterion bench `cpu_reference` (64 rollouts x 100 steps of the male
   actor, contacts off, 1 and 2 threads; criterion's medians) beside
   `mujoco.rollout.rollout` on the same MJCF and batch shape (median of REPEATS).
2. One larger batch (4096 rollouts x 100 steps, contacts off) three ways:
   `bodygen bench --backend gpu` (the WGSL kernel on the default adapter:
   lavapipe on a machine without a GPU), `bodygen bench --backend cpu` on 2
   threads, and mujoco.rollout on 2 threads; medians of REPEATS, interleaved.

Needs: pip install mujoco numpy; a Rust toolchain; for the GPU row a Vulkan
driver (apt-get install mesa-vulkan-drivers). From the repository root:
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
BODYGEN = ROOT / "target/release/bodygen"
REPEATS = 5


def criterion_steps_per_second(threads, rollouts, horizon):
    est = ROOT / f"target/criterion/cpu_reference/rollouts_{threads}thread/new/estimates.json"
    median_ns = json.loads(est.read_text())["median"]["point_estimate"]
    return rollouts * horizon / (median_ns * 1e-9)


def mujoco_steps_per_second(threads, rollouts, horizon):
    model = mujoco.MjModel.from_xml_path(str(ROOT / "scenes/actors/male.xml"))
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    datas = [mujoco.MjData(model) for _ in range(threads)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, datas[0], state0, spec)
    initial = np.tile(state0, (rollouts, 1))
    control = np.random.default_rng(7).uniform(-1, 1, size=(rollouts, horizon, model.nu))
    rollout.rollout(model, datas, initial, control, persistent_pool=True)
    t0 = time.perf_counter()
    rollout.rollout(model, datas, initial, control, persistent_pool=True)
    return rollouts * horizon / (time.perf_counter() - t0)


def bodygen_steps_per_second(backend, rollouts, horizon, threads=2):
    cmd = [str(BODYGEN), "bench", "--backend", backend, "--no-contacts", "--rollouts", str(rollouts),
           "--horizon", str(horizon), "--threads", str(threads), "--json"]
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    line = json.loads(out.strip().splitlines()[-1])
    return line["steps_per_second"], line["adapter"]


def main():
    subprocess.run(["cargo", "build", "--release"], cwd=ROOT, check=True, stderr=subprocess.DEVNULL)
    subprocess.run(["cargo", "bench", "--bench", "cpu_reference", "--", "rollouts"],
                   cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    print(f"male actor, contacts off, timestep 0.002 s, mujoco {mujoco.__version__}")
    print("\n1. criterion (CPU reference, 64 rollouts x 100 steps) beside mujoco.rollout")
    print(f"{'threads':>7} {'bodygen cpu steps/s':>20} {'mujoco steps/s':>16} {'ratio':>7}")
    for threads in (1, 2):
        ours = criterion_steps_per_second(threads, 64, 100)
        theirs = statistics.median(mujoco_steps_per_second(threads, 64, 100) for _ in range(REPEATS))
        print(f"{threads:>7} {ours:>20.0f} {theirs:>16.0f} {ours / theirs:>7.2f}")

    rollouts, horizon = 4096, 100
    gpu, cpu, muj = [], [], []
    adapter = ""
    for _ in range(REPEATS):
        g, adapter = bodygen_steps_per_second("gpu", rollouts, horizon)
        gpu.append(g)
        cpu.append(bodygen_steps_per_second("cpu", rollouts, horizon, threads=2)[0])
        muj.append(mujoco_steps_per_second(2, rollouts, horizon))
    g, c, m = statistics.median(gpu), statistics.median(cpu), statistics.median(muj)
    print(f"\n2. {rollouts} rollouts x {horizon} steps, medians of {REPEATS}")
    print(f"   bodygen gpu ({adapter}): {g:.0f} steps/s")
    print(f"   bodygen cpu reference, 2 threads: {c:.0f} steps/s")
    print(f"   mujoco.rollout, 2 threads:        {m:.0f} steps/s")
    print(f"   gpu / mujoco(2 threads) = {g / m:.2f}, gpu / cpu reference(2 threads) = {g / c:.2f}")


if __name__ == "__main__":
    main()
