#!/usr/bin/env python3
"""A composed scene in MuJoCo beside bodygen, contacts on.

`bodygen scene --mjcf` writes the scene (the actor placed in its
environment) as MJCF. MuJoCo loads that file, and then:

1. Trajectories while nothing touches. The same controls (small sinusoids
   from the start pose, 1 s) are stepped by `bodygen simulate` (the f64 CPU
   reference) and by `mujoco.mj_step`, MuJoCo reporting no contact at any
   step. They are compared twice: as written, where the elbows start at
   their lower limits, and with the joint limits off in both files, the
   other constraint whose model differs.
2. Throughput with contacts on. 4096 rollouts × 100 steps of controls drawn
   uniformly in each motor's range. `bodygen bench --backend gpu
   --given-controls` is the kernel with contacts on, each rollout with its
   own uploaded controls; `mujoco.rollout` runs on 2 threads. Medians of
   REPEATS rounds, interleaved. The share of MuJoCo's steps with a contact
   is printed beside them.

The contact models differ:

- bodygen: an implicit penalty spring-damper on the deepest point of each
  sphere–box or capsule–box pair (stiffness and damping from the file's
  `bodygen_contact_*` numerics). No friction.
- MuJoCo: its soft-constraint solver (default solref, solimp, pyramidal
  friction cones, friction 1) for the pairs its contype/conaffinity filter
  passes. The writer keeps those to the pairs bodygen collides, and says so
  when it cannot.

So trajectories agree only while nothing touches; with contacts on, the
timing compares two ways of doing the same job, not the same arithmetic.

Needs: pip install mujoco numpy, and target/release/bodygen (cargo build
--release). From the repository root:
  python3 benches/compare_mujoco_scene.py [--scene obstacle] [--actor male]
"""

import argparse
import json
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

ROOT = Path(__file__).resolve().parent.parent
BODYGEN = ROOT / "target/release/bodygen"
REPEATS = 5
ROLLOUTS, HORIZON = 4096, 100


def run(*args):
    return subprocess.run([str(BODYGEN), *args], cwd=ROOT, check=True, capture_output=True, text=True)


def ctrl_range(model):
    lo = np.where(model.actuator_ctrllimited, model.actuator_ctrlrange[:, 0], -1.0)
    hi = np.where(model.actuator_ctrllimited, model.actuator_ctrlrange[:, 1], 1.0)
    return lo, hi


def trajectories_agree(xml, work):
    """Steps both simulators with small sinusoids for 1 s from the start pose;
    the largest joint gap and the MuJoCo steps with a contact or an active
    joint limit (its other constraint)."""
    model = mujoco.MjModel.from_xml_path(str(xml))
    steps = int(round(1.0 / model.opt.timestep))
    t = np.arange(steps)[:, None] * model.opt.timestep
    lo, hi = ctrl_range(model)
    ctrl = 0.15 * (hi - lo) / 2 * np.sin(2 * np.pi * (0.5 + 0.1 * np.arange(model.nu))[None, :] * t)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu)]
    ctrl_csv = work / "ctrl.csv"
    np.savetxt(ctrl_csv, ctrl, delimiter=",", header=",".join(names), comments="")
    traj = work / "traj.csv"
    run("simulate", "--model", str(xml), "--ctrl", str(ctrl_csv), "--out", str(traj))
    ours = np.genfromtxt(traj, delimiter=",", names=True)
    data = mujoco.MjData(model)
    gap, touching, limited = 0.0, 0, 0
    for k in range(steps):
        data.ctrl[:] = ctrl[k]
        mujoco.mj_step(model, data)
        touching += data.ncon > 0
        limited += data.nefc > data.ncon
        for j in range(model.njnt):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
            gap = max(gap, abs(ours[name][k + 1] - data.qpos[model.jnt_qposadr[j]]))
    return steps, gap, touching, limited


def mujoco_steps_per_second(model, control, threads=2):
    datas = [mujoco.MjData(model) for _ in range(threads)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, datas[0], state0, spec)
    initial = np.tile(state0, (control.shape[0], 1))
    rollout.rollout(model, datas, initial, control, persistent_pool=True)
    t0 = time.perf_counter()
    rollout.rollout(model, datas, initial, control, persistent_pool=True)
    return control.shape[0] * control.shape[1] / (time.perf_counter() - t0)


def contact_share(model, control, rollouts=64):
    """Share of steps with a contact, over the first `rollouts` rollouts."""
    data = mujoco.MjData(model)
    touching = total = 0
    for r in range(rollouts):
        mujoco.mj_resetData(model, data)
        for k in range(control.shape[1]):
            data.ctrl[:] = control[r, k]
            mujoco.mj_step(model, data)
            touching += data.ncon > 0
            total += 1
    return touching / total


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scene", default="obstacle")
    p.add_argument("--actor", default="male")
    args = p.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bodygen-mujoco-"))
    xml = work / f"{args.scene}-{args.actor}.xml"
    notes = run("scene", "--scene", args.scene, "--actor", args.actor, "--mjcf", str(xml)).stderr
    model = mujoco.MjModel.from_xml_path(str(xml))
    print(f"{args.actor} in {args.scene}: {model.nbody - 1} bodies, {model.njnt} joints, "
          f"{model.ngeom} geoms, mujoco {mujoco.__version__}")
    for line in notes.splitlines():
        if line.startswith("note:"):
            print(" ", line)

    print("\n1. 1 s of small sinusoids from the start pose, bodygen simulate beside mujoco.mj_step:")
    unlimited = work / "limits-off.xml"
    unlimited.write_text(xml.read_text().replace('limit="enable"', 'limit="disable"'))
    for label, path in (("as written", xml), ("joint limits off in both", unlimited)):
        steps, gap, touching, limited = trajectories_agree(path, work)
        print(f"   {label}: largest |qpos gap| {gap:.2e} (rad or m) over {steps} steps; MuJoCo steps "
              f"with a contact {touching}, with a joint at its limit {limited}")
    print("   (the joint limits differ: bodygen's penalty spring-damper, MuJoCo's soft constraint)")

    lo, hi = ctrl_range(model)
    control = lo + (hi - lo) * np.random.default_rng(7).random((ROLLOUTS, HORIZON, model.nu))
    gpu, muj = [], []
    adapter = ""
    for _ in range(REPEATS):
        out = run("bench", "--backend", "gpu", "--given-controls", "--scene", args.scene, "--actor", args.actor,
                  "--rollouts", str(ROLLOUTS), "--horizon", str(HORIZON), "--json").stdout
        line = json.loads(out.strip().splitlines()[-1])
        gpu.append(line["steps_per_second"])
        adapter = line["adapter"]
        muj.append(mujoco_steps_per_second(model, control))
    g, m = statistics.median(gpu), statistics.median(muj)
    print(f"\n2. {ROLLOUTS} rollouts x {HORIZON} steps, contacts on, controls uniform in range, "
          f"medians of {REPEATS} interleaved rounds")
    print(f"   bodygen kernel ({adapter}): {g:.0f} steps/s")
    print(f"   mujoco.rollout, 2 threads: {m:.0f} steps/s")
    print(f"   kernel / mujoco = {g / m:.2f}; MuJoCo steps with a contact: {contact_share(model, control):.1%}")


if __name__ == "__main__":
    main()
