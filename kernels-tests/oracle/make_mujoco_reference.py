#!/usr/bin/env python3
"""Writes the MuJoCo reference trajectories that kernels-tests/mujoco_reference.rs
compares bodygen's CPU dynamics with.

For each model: seeded random controls (some outside ctrlrange, to exercise the
clamps) for 1 s of steps at the model's timestep, stepped by MuJoCo (mj_step,
Euler integrator) with contacts disabled. The script refuses to write a
reference in which a joint limit became active (MuJoCo's constraint solver and
bodygen's penalties differ there by design). Output, per model NAME:
  NAME.ctrl.csv  header of actuator names, row k = controls during step k
  NAME.traj.csv  the format of `bodygen simulate` (step,time,qpos…,qvel…,sites…)

Needs: pip install mujoco numpy. Run from the repository root:
  python3 kernels-tests/oracle/make_mujoco_reference.py
"""

import sys
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parent
MODELS = {
    "chain": ROOT / "kernels-tests/models/chain.xml",
    "frames": ROOT / "kernels-tests/models/frames.xml",
    "flags": ROOT / "kernels-tests/models/flags.xml",
    "male": ROOT / "scenes/actors/male.xml",
    "female": ROOT / "scenes/actors/female.xml",
}
# Control amplitude per model: large enough to move every joint and hit the
# clamps, small enough that the actors stay inside their joint ranges.
AMPLITUDE = {"flags": 2.5, "chain": 1.6, "frames": 1.5, "male": 0.12, "female": 0.12}


def smooth_controls(rng, steps, nu, amplitude):
    """Random controls that change every 25 steps, linearly interpolated."""
    knots = rng.uniform(-amplitude, amplitude, size=(steps // 25 + 2, nu))
    t = np.arange(steps) / 25.0
    i = t.astype(int)
    w = (t - i)[:, None]
    return knots[i] * (1 - w) + knots[i + 1] * w


def fmt(x):
    return repr(float(x))


def main():
    for name, path in MODELS.items():
        model = mujoco.MjModel.from_xml_path(str(path))
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        data = mujoco.MjData(model)
        steps = int(round(1.0 / model.opt.timestep))
        rng = np.random.default_rng(sum(map(ord, name)))
        ctrl = smooth_controls(rng, steps, model.nu, AMPLITUDE[name])
        act_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(model.nu)]
        # The actors' elbows start at their lower limit (a straight arm): flex them.
        for a, act in enumerate(act_names):
            if act.startswith("elbow"):
                ctrl[:, a] = np.abs(ctrl[:, a]) + 0.02
        jnt_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
        site_names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in range(model.nsite)]
        header = ["step", "time"] + jnt_names + [f"{j}.v" for j in jnt_names]
        header += [f"{s}.{a}" for s in site_names for a in "xyz"]
        mujoco.mj_forward(model, data)
        rows = []

        def record(k):
            row = [str(k), fmt(data.time)] + [fmt(x) for x in data.qpos] + [fmt(x) for x in data.qvel]
            row += [fmt(x) for x in data.site_xpos.ravel()]
            rows.append(",".join(row))

        record(0)
        for k in range(steps):
            data.ctrl[:] = ctrl[k]
            mujoco.mj_step(model, data)
            if data.nefc > 0:
                which = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, model.dof_jntid[data.efc_id[i]]) for i in range(data.nefc)]
                sys.exit(f"{name}: joint limit of {which} became active at step {k}; lower AMPLITUDE['{name}']")
            # mj_step leaves positions-dependent quantities at the start of the
            # step; bring the sites to the new state before recording them.
            mujoco.mj_kinematics(model, data)
            record(k + 1)
        with open(OUT / f"{name}.ctrl.csv", "w") as f:
            f.write(",".join(act_names) + "\n")
            for row in ctrl:
                f.write(",".join(fmt(x) for x in row) + "\n")
        with open(OUT / f"{name}.traj.csv", "w") as f:
            f.write(",".join(header) + "\n" + "\n".join(rows) + "\n")
        span = np.ptp([[float(x) for x in r.split(",")[2 : 2 + model.nq]] for r in rows], axis=0)
        print(f"{name}: {steps} steps, mujoco {mujoco.__version__}, joint travel {np.round(span, 3).tolist()}")


if __name__ == "__main__":
    main()
