"""The Python package against the library's CLI and its own references:
every call, on the software adapter (lavapipe) or any other. Run from the
repository with `pytest python/tests` after `pip install ./python`."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import bodygen

ROOT = Path(__file__).resolve().parents[2]
FIT_RESULTS = ROOT / "kernels-tests" / "data" / "fit" / "results"


@pytest.fixture(scope="module")
def scene():
    return bodygen.Scene("standing", "male")


@pytest.fixture(scope="module")
def reach(scene):
    return bodygen.synth(scene, target=8, seed=3)


def random_controls(model, n, horizon, seed):
    """Controls drawn inside each motor's range (±1 where unlimited)."""
    rng = np.random.default_rng(seed)
    lo, hi = model.ctrlrange.T
    lo = np.where(np.isfinite(lo), lo, -1.0)
    hi = np.where(np.isfinite(hi), hi, 1.0)
    return lo + (hi - lo) * rng.random((n, horizon, model.nu))


# ---- Scene and Model ------------------------------------------------------


def test_a_scene_names_its_parts(scene):
    m = scene.model
    assert scene.environment == "standing" and scene.actor == "male"
    assert scene.targets.shape == (18, 3)
    assert len(m.joints) == m.nv and len(m.actuators) == m.nu
    assert {"wrist_r", "wrist_l", "head"} <= set(m.sites)
    assert m.initial_state.shape == (2 * m.nv,)
    # The reach point is above its target (the hand's clearance).
    r = scene.reach_point(5)
    assert r[2] > scene.targets[4][2] and np.allclose(r[:2], scene.targets[4][:2])
    with pytest.raises(ValueError, match="target 19 does not exist"):
        scene.reach_point(19)


def test_a_model_loads_from_mjcf_and_bad_files_say_where(tmp_path):
    m = bodygen.Model.from_mjcf(ROOT / "scenes" / "actors" / "male.xml")
    assert m.nv > 10 and "wrist_r" in m.sites
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><joint type='hinge' axis='0 0 x'/></body></worldbody></mujoco>")
    with pytest.raises(bodygen.BodygenError, match=r"bad.xml:1:\d+"):
        bodygen.Model.from_mjcf(bad)
    with pytest.raises(OSError, match="nothing-here.xml"):
        bodygen.Model.from_mjcf(tmp_path / "nothing-here.xml")
    with pytest.raises(ValueError, match="no environment called"):
        bodygen.Scene("moon", "male")


def test_scenes_and_models_pickle_as_what_they_were_loaded_from(scene, tmp_path, monkeypatch):
    import pickle
    import shutil

    for before in [scene, bodygen.Scene("obstacle", "female")]:
        after = pickle.loads(pickle.dumps(before))
        assert (after.environment, after.actor) == (before.environment, before.actor)
        assert np.array_equal(after.targets, before.targets)
    # A model pickles alone too, the scene's and one from a file, which is
    # found again from another working directory.
    mjcf = tmp_path / "male.xml"
    shutil.copy(ROOT / "scenes" / "actors" / "male.xml", mjcf)
    monkeypatch.chdir(tmp_path)
    from_file = bodygen.Model.from_mjcf("male.xml")
    for before in [scene.model, from_file]:
        blob = pickle.dumps(before)
        monkeypatch.chdir(ROOT)
        after = pickle.loads(blob)
        monkeypatch.chdir(tmp_path)
        assert (after.name, after.joints, after.sites) == (before.name, before.joints, before.sites)
        c = np.full((20, before.nu), 0.3)
        assert np.array_equal(bodygen.simulate(after, c)["qpos"], bodygen.simulate(before, c)["qpos"])


# ---- simulate and rollout ---------------------------------------------------


def test_simulate_equals_the_cli(scene, tmp_path):
    m = scene.model
    ctrl = random_controls(m, 1, 40, seed=1)[0]
    model_path = ROOT / "scenes" / "actors" / "male.xml"
    actor = bodygen.Model.from_mjcf(model_path)
    ctrl = random_controls(actor, 1, 40, seed=1)[0]
    ours = bodygen.simulate(actor, ctrl)
    ctrl_path = tmp_path / "ctrl.csv"
    pd.DataFrame(ctrl, columns=actor.actuators).to_csv(ctrl_path, index=False)
    out = tmp_path / "traj.csv"
    bodygen.cli("simulate", "--model", str(model_path), "--ctrl", str(ctrl_path), "--out", str(out))
    theirs = pd.read_csv(out)
    assert len(theirs) == 41 == ours["qpos"].shape[0]
    for j, name in enumerate(actor.joints):
        col = next(c for c in theirs.columns if c in (f"qpos.{name}", f"{name}.qpos", name))
        np.testing.assert_allclose(theirs[col], ours["qpos"][:, j], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(theirs["time"], ours["time"], atol=1e-12)


def test_the_reference_rollout_is_simulate(scene):
    m = scene.model
    control = random_controls(m, 3, 25, seed=2)
    start = np.tile(m.initial_state, (3, 1))
    state, cost, wrists = bodygen.rollout(scene, start, control, backend="cpu")
    assert cost is None and state.shape == (3, 2 * m.nv) and wrists.shape == (3, 25, 2, 3)
    for i in range(3):
        sim = bodygen.simulate(m, control[i])
        np.testing.assert_array_equal(state[i, : m.nv], sim["qpos"][-1])
        np.testing.assert_array_equal(state[i, m.nv :], sim["qvel"][-1])
        site = [m.sites.index("wrist_r"), m.sites.index("wrist_l")]
        np.testing.assert_array_equal(wrists[i], sim["site_xpos"][1:, site])


def test_the_kernel_matches_its_mirror_and_the_reference(scene):
    m = scene.model
    n, horizon = 16, 30
    control = random_controls(m, n, horizon, seed=4) * 0.5
    rng = np.random.default_rng(5)
    start = np.tile(m.initial_state, (n, 1))
    start[:, m.nv :] = 0.05 * rng.standard_normal((n, m.nv))
    gpu = bodygen.rollout(scene, start, control, backend="gpu")
    mirror = bodygen.rollout(scene, start, control, backend="mirror")
    ref = bodygen.rollout(scene, start, control, backend="cpu")
    # The kernel and its mirror do the same f32 arithmetic.
    np.testing.assert_allclose(gpu[0], mirror[0], rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(gpu[1], mirror[1], rtol=1e-4, atol=1e-3)
    np.testing.assert_allclose(gpu[2], mirror[2], atol=1e-4)
    # f32 against the f64 reference over 30 steps (60 ms): the wrists within 2 mm.
    np.testing.assert_allclose(gpu[2], ref[2], atol=2e-3)
    assert np.all(np.isfinite(gpu[1]))


def test_the_wrists_can_be_left_out(scene):
    m = scene.model
    control = random_controls(m, 8, 20, seed=9)
    for backend in ["gpu", "mirror", "cpu"]:
        full = bodygen.rollout(scene, m.initial_state, control, backend=backend)
        bare = bodygen.rollout(scene, m.initial_state, control, backend=backend, wrists=False)
        assert bare[2] is None and full[2].shape == (8, 20, 2, 3)
        np.testing.assert_array_equal(bare[0], full[0])
        if full[1] is not None:
            np.testing.assert_array_equal(bare[1], full[1])


def test_contacts_off_changes_nothing_when_nothing_touches(scene):
    m = scene.model
    control = np.zeros((2, 10, m.nu))
    start = np.tile(m.initial_state, (2, 1))
    on = bodygen.rollout(scene, start, control, backend="mirror", contacts=True)
    off = bodygen.rollout(scene, start, control, backend="mirror", contacts=False)
    np.testing.assert_allclose(on[0], off[0], atol=1e-6)


def test_bad_arrays_say_which_argument_and_what_shape(scene):
    m = scene.model
    control = np.zeros((4, 10, m.nu))
    with pytest.raises(ValueError, match=rf"initial_state: expected shape \(4, {2 * m.nv}\)"):
        bodygen.rollout(scene, np.zeros((4, 3)), control, backend="mirror")
    with pytest.raises(ValueError, match=rf"control: expected shape \(rollouts, steps, {m.nu}\)"):
        bodygen.rollout(scene, m.initial_state, np.zeros((4, 10)), backend="mirror")
    with pytest.raises(ValueError, match=r"control: expected shape \(4, steps"):
        bodygen.rollout(scene, m.initial_state, np.zeros((4, 10, m.nu + 1)), backend="mirror")
    with pytest.raises(ValueError, match=rf"initial_state: expected shape \(4, {2 * m.nv}\).*given \(2, "):
        bodygen.rollout(scene, np.zeros((2, 2 * m.nv)), control, backend="mirror")
    bad = control.copy()
    bad[1, 2, 3] = np.nan
    with pytest.raises(ValueError, match=r"control: rollout 1, entry 2\d"):
        bodygen.rollout(scene, m.initial_state, bad, backend="mirror")
    with pytest.raises(ValueError, match="backend \"tpu\""):
        bodygen.rollout(scene, m.initial_state, control, backend="tpu")
    with pytest.raises(ValueError, match=r"ctrl: expected shape \(steps, "):
        bodygen.simulate(m, np.zeros(5))
    with pytest.raises(ValueError, match="expected a float array"):
        bodygen.simulate(m, [["a"]])


def test_simulate_refuses_what_it_cannot_keep_and_steps_a_model_without_motors(scene, tmp_path):
    m = scene.model
    with pytest.raises(ValueError, match="ctrl: 2000000 steps; simulate takes at most 1000000"):
        bodygen.simulate(m, np.broadcast_to(0.0, (2_000_000, m.nu)))
    bad = np.zeros((5, m.nu))
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match="ctrl: row 3, entry 2 is NaN"):
        bodygen.simulate(m, bad)
    start = m.initial_state
    start[1] = np.inf
    with pytest.raises(ValueError, match="initial_state: row 0, entry 1 is inf"):
        bodygen.simulate(m, np.zeros((5, m.nu)), start)
    world = bodygen.Model.from_mjcf(ROOT / "scenes" / "environments" / "standing.xml")
    assert world.nu == 0
    out = bodygen.simulate(world, np.zeros((3, 0)))
    assert out["time"].shape == (4,)


def test_a_diverging_rollout_raises_on_every_backend(scene):
    m = scene.model
    start = np.tile(m.initial_state, (2, 1))
    start[1, m.nv :] = 1e30
    control = np.zeros((2, 10, m.nu))
    for backend in ["gpu", "mirror", "cpu"]:
        with pytest.raises(bodygen.BodygenError, match="diverged"):
            bodygen.rollout(scene, start, control, backend=backend)


def test_whole_numbers_are_not_truncated(scene):
    with pytest.raises(TypeError, match="target: expected a whole number, given 2.9"):
        bodygen.synth(scene, 2.9)
    with pytest.raises(ValueError, match="seed: expected a whole number of at least 0"):
        bodygen.synth(scene, 3, seed=-1)
    with pytest.raises(TypeError, match="targets: expected target ids"):
        bodygen.plan(scene, targets="12")
    with pytest.raises(ValueError, match="targets: give at least one"):
        bodygen.plan(scene, targets=[])
    with pytest.raises(ValueError, match="models: linh given more than once"):
        bodygen.infer(scene, bodygen.synth(scene, 3)["recording"], models=["linh", "linh"])
    with pytest.raises(ValueError, match="models: give at least one"):
        bodygen.Stream(scene, [])


def test_a_1d_start_is_every_rollouts(scene):
    m = scene.model
    control = random_controls(m, 3, 5, seed=7)
    a = bodygen.rollout(scene, m.initial_state, control, backend="mirror")
    b = bodygen.rollout(scene, np.tile(m.initial_state, (3, 1)), control, backend="mirror")
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


# ---- plan ------------------------------------------------------------------


def test_plan_gives_wrist_paths_and_refuses_unknown_settings(scene):
    table = bodygen.plan(scene, targets=[3, 12], samples=32, iterations=1, executed=8, seed=2)
    assert list(table.columns) == ["target", "step", "time"] + [
        f"wrist_{s}.{a}" for s in "rl" for a in "xyz"
    ]
    assert sorted(table.target.unique()) == [3, 12] and len(table) == 16
    closest = table.attrs["closest"]
    assert list(closest.target) == [3, 12] and np.all(closest.closest > 0)
    again = bodygen.plan(scene, targets=[3, 12], samples=32, iterations=1, executed=8, seed=2)
    pd.testing.assert_frame_equal(table, again)
    with pytest.raises(ValueError, match='no setting "sample"'):
        bodygen.plan(scene, targets=[3], sample=3)
    with pytest.raises(ValueError, match="targets: expected a whole number of at least 1, given 0"):
        bodygen.plan(scene, targets=[0])
    with pytest.raises(ValueError, match="target 19 does not exist: targets are 1 to 18"):
        bodygen.plan(scene, targets=[19])
    # A goal at people's pace: 0.3 s in, the wrist is still far from where the race has taken it.
    fast = bodygen.plan(scene, targets=[5], samples=32, iterations=1, executed=15)
    slow = bodygen.plan(scene, targets=[5], samples=32, iterations=1, executed=15, tempo=1.3)
    assert slow.attrs["closest"].closest[0] > fast.attrs["closest"].closest[0] + 0.1
    with pytest.raises(ValueError, match="tempo_lead without tempo"):
        bodygen.plan(scene, targets=[5], tempo_lead=0.1)
    defaults = bodygen.plan_defaults()
    assert defaults["samples"] > 0 and defaults["tempo"] is None and defaults["tempo_lead"] == 0.1
    # f32 settings as the decimals they were written as.
    assert defaults["weights"] == [5.0, 0.1, 0.001, 0.0005] and defaults["lambda_"] == 0.05


# ---- recordings, synth, infer, stream ---------------------------------------


def test_a_synthetic_reach_reads_back(reach, tmp_path):
    rec = reach["recording"]
    assert reach["target"] == 8 and reach["hand"] in ("left", "right")
    assert rec.positions.shape == (len(rec), 19, 3) and rec.joints[0] == "neck"
    assert reach["qpos"].shape[0] == len(rec) and reach["wrists"].shape == (len(rec), 2, 3)
    # Right, then left: the reaching hand moves further.
    travel = np.abs(np.diff(reach["wrists"], axis=0)).sum(axis=(0, 2))
    assert (travel[0] > travel[1]) == (reach["hand"] == "right")
    rec.write_compact(tmp_path / "reach.csv")
    back = bodygen.read_recording(tmp_path / "reach.csv")
    np.testing.assert_allclose(back.times, rec.times, atol=1e-4)
    np.testing.assert_allclose(back.positions, rec.positions, atol=1e-4)
    rec.write_panoptic(tmp_path / "panoptic")
    assert len(bodygen.read_recording(tmp_path / "panoptic")) == len(rec)
    with pytest.raises(ValueError, match="hand \"middle\""):
        bodygen.synth(bodygen.Scene(), 3, hand="middle")


def test_a_bad_recording_says_what_and_where(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("frame,time,neck.x\n0,0,1\n")
    with pytest.raises((ValueError, bodygen.BodygenError), match="bad.csv"):
        bodygen.read_recording(bad)


def test_infer_equals_the_cli(scene, reach, tmp_path):
    path = tmp_path / "reach.csv"
    reach["recording"].write_compact(path)
    models = ["distance", "linh", "paramh"]
    ours = bodygen.infer(scene, path, models=models)
    out = tmp_path / "posteriors.csv"
    bodygen.cli("infer", "--recording", str(path), "--models", ",".join(models), "--out", str(out))
    theirs = pd.read_csv(out)
    assert list(ours.columns) == list(theirs.columns)
    assert len(ours) == len(theirs) == 3 * 5 * 18
    for c in ["stop", "frame", "target"]:
        np.testing.assert_array_equal(ours[c], theirs[c])
    assert list(ours.model) == list(theirs.model)
    np.testing.assert_allclose(ours.time, theirs.time, atol=5e-5)
    np.testing.assert_allclose(ours.probability, theirs.probability, atol=5e-7)
    # Each model's posterior sums to one at every stop.
    sums = ours.groupby(["model", "stop"]).probability.sum()
    np.testing.assert_allclose(sums, 1.0, atol=1e-9)


def test_the_stream_says_what_infer_does(scene, reach):
    rec = reach["recording"]
    models = ["distance", "paramh"]
    stream = bodygen.Stream(scene, models)
    streamed = []
    for t, frame, confidence in zip(rec.times, rec.positions, rec.confidence):
        joints = {
            name: [*p, c] for name, p, c in zip(rec.joints, frame, confidence) if np.isfinite(c)
        }
        streamed.append(stream.push({"time": float(t), "joints": joints}))
    assert stream.frames == len(rec)
    offline = bodygen.infer(scene, rec, models=models, stops=[0.5, 0.8])
    for (model, frame), rows in offline.groupby(["model", "frame"]):
        np.testing.assert_allclose(streamed[frame][model], rows.probability, atol=1e-9)
    nan = {"time": 1e3, "joints": {**joints, "neck": [np.nan, 0.0, 1.0]}}
    with pytest.raises(ValueError, match="joint neck: x is nan"):
        stream.push(nan)
    with pytest.raises(ValueError, match="frame: missing joints"):
        stream.push({"time": 1e3, "joints": {}})
    again = {"time": float(rec.times[-1]), "joints": joints}
    with pytest.raises(ValueError, match="is not after the previous frame"):
        stream.push(again)
    with pytest.raises(ValueError, match="frame"):
        stream.push('{"time": 1e9, "joints": {"elbow": [0, 0, 0]}}')


def frames_of(rec):
    """The recording's frames as the stream takes them."""
    for t, frame, confidence in zip(rec.times, rec.positions, rec.confidence):
        joints = {
            name: [*p, c] for name, p, c in zip(rec.joints, frame, confidence) if np.isfinite(c)
        }
        yield {"time": float(t), "joints": joints}


def test_the_streams_bodygen_is_infers_where_a_window_ends(scene, reach):
    rec = reach["recording"]
    end = 40  # BodyGen's windows of 10 frames start at frames 1, 11, 21, 31: one ends here
    stream = bodygen.Stream(scene, ["bodygen"])
    for i, frame in enumerate(frames_of(rec)):
        last = stream.push(frame)
        if i == end:
            break
    offline = bodygen.infer(scene, rec, models=["bodygen"], stops=[end / (len(rec) - 1)])
    assert offline.frame.iloc[0] == end
    (model,) = last
    np.testing.assert_allclose(last[model], offline.probability, atol=1e-9)


# ---- run, read_results, fit ------------------------------------------------


def standing_trials(tmp_path, targets, models=""):
    """Experiment 1's standing trials of the male actor to `targets`,
    synthesised, and an experiment file of just them (stops at 35 and 65 %;
    `models`: a TOML `[models]` table, or nothing for the defaults)."""
    recordings = tmp_path / "recordings"
    trials = ",".join(f"standing-male-t{t:02d}" for t in targets)
    bodygen.cli("synth", "--experiment", "exp1", "--trials", trials, "--out", str(recordings))
    experiment = tmp_path / "small.toml"
    experiment.write_text(
        'name = "small"\nstops = [0.35, 0.65]\n[targets]\nlayout = "fixed"\n'
        '[[conditions]]\nenvironment = "standing"\nactors = ["male"]\n'
        f"targets = {list(targets)}\n" + models
    )
    return experiment, recordings


def test_run_and_read_results(tmp_path):
    experiment, recordings = standing_trials(tmp_path, [1, 5, 9])
    out = tmp_path / "results"
    report = bodygen.run(str(experiment), recordings, out, models=["distance", "linh"], progress=False)
    assert report["computed"] == 3
    assert set(report["temperatures"]) == {"distance", "linh"}
    assert all(t > 0 for t in report["temperatures"].values())
    assert report["calibration"].startswith("temperatures: distance ×")
    tables = bodygen.read_results(out)
    assert {"posteriors", "summary", "steps", "calibrated"} <= set(tables)
    assert set(tables["calibrated"].model) == {"distance", "linh"}
    post = tables["posteriors"]
    assert set(post.model) == {"distance", "linh"}
    again = bodygen.run(str(experiment), recordings, out, models=["distance", "linh"], progress=False, resume=True)
    assert again["computed"] == 0 and again["skipped"] == 3
    # A trial file deleted after the tables were written: they are refused,
    # naming it, until a resumed run rewrites them.
    (out / "trials" / "standing-male-t05.json").unlink()
    with pytest.raises(ValueError, match="no trial file for standing-male-t05"):
        bodygen.read_results(out)
    again = bodygen.run(str(experiment), recordings, out, models=["distance", "linh"], progress=False, resume=True)
    assert again["computed"] == 1
    assert len(set(bodygen.read_results(out)["posteriors"].trial)) == 3
    with pytest.raises(ValueError, match="shard"):
        bodygen.run(str(experiment), recordings, tmp_path / "x", shard="3/2")
    with pytest.raises((ValueError, OSError, bodygen.BodygenError), match="run.json"):
        bodygen.read_results(recordings)


def test_ctrl_c_stops_a_run_and_resume_goes_on(tmp_path):
    """KeyboardInterrupt reaches a run at its next check (not at its end),
    says how many trials are finished, and a resumed run finishes them."""
    import _thread
    import signal
    import threading
    import time

    experiment, recordings = standing_trials(
        tmp_path,
        [2, 5, 9, 11, 14, 17],
        "[models]\nbodygen_samples = 8\nbodygen_horizon = 4\nbodygen_runs = 1\nbodygen_iterations = 1\n"
        "bodygen_q = [8]\nbodygen_value = false\n",
    )
    out = tmp_path / "results"

    # Ctrl-C once the first trial is on disk, with five still to plan, rather
    # than after a fixed time: with the device already open (the suite's
    # earlier tests open it) these small trials took less than the half
    # second the test once waited, and the run ended before it.
    returned = threading.Event()

    def interrupt_after_the_first_trial():
        for _ in range(1200):
            if returned.is_set():
                return
            if list((out / "trials").glob("*.json")):
                break
            time.sleep(0.05)
        if not returned.is_set():
            _thread.interrupt_main()

    # Python's own Ctrl-C handler, whatever the test was started with: a
    # shell's background job starts with SIGINT ignored, and then Python
    # installs none and interrupt_main does nothing.
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    threading.Thread(target=interrupt_after_the_first_trial, daemon=True).start()
    try:
        with pytest.raises(KeyboardInterrupt, match=r"of this run's 6 trials are finished.*resume"):
            bodygen.run(str(experiment), recordings, out, progress=False)
    finally:
        returned.set()
        signal.signal(signal.SIGINT, before)
    finished = len(list((out / "trials").glob("*.json")))
    assert finished < 6
    report = bodygen.run(str(experiment), recordings, out, progress=False, resume=True)
    assert (report["skipped"], report["computed"]) == (finished, 6 - finished)
    assert len(set(bodygen.read_results(out)["posteriors"].trial)) == 6


def observers(d, mix, subjects=16, seed=4):
    """Synthetic observers of the fitting fixture: their answers and truth."""
    answers, truth = d / "answers.csv", d / "truth.csv"
    bodygen.cli(
        "observers", "--experiment", str(FIT_RESULTS.parent / "experiment.toml"),
        "--results", str(FIT_RESULTS), "--subjects", str(subjects), "--mix", mix,
        "--seed", str(seed), "--out", str(answers), "--truth", str(truth),
    )
    return answers, truth


@pytest.fixture(scope="module")
def observed(tmp_path_factory):
    return observers(tmp_path_factory.mktemp("observers"), "bodygen:0.5,distance:0.5", subjects=24)


def test_pointwise_log_likelihoods_sum_to_the_fit(observed):
    answers, truth = observed
    result = bodygen.fit(FIT_RESULTS, pd.read_csv(answers), truth=truth, bootstrap=50, draws=8)
    pw = result.pointwise
    subjects = result.tables["subjects"]
    n_answers = len(pd.read_csv(answers))
    assert len(pw) == n_answers * len(result.models)
    held = pw[pw.held_out].groupby(["subject", "model"]).log_likelihood.sum()
    for _, row in subjects.iterrows():
        # subjects.csv has four decimals.
        assert held[(row.subject, row.model)] == pytest.approx(row.test_log_likelihood, abs=5e-5)
    ll = result.log_likelihood
    assert set(ll) == set(result.models)
    for m, a in ll.items():
        assert a.shape == (1, 8, n_answers) and np.all(a <= 0)


@pytest.mark.parametrize("generator", ["bodygen", "paramh"])
def test_arviz_ranks_the_generating_model_first(generator, tmp_path):
    az = pytest.importorskip("arviz")
    answers, truth = observers(tmp_path, f"{generator}:1")
    result = bodygen.fit(FIT_RESULTS, answers, truth=truth, bootstrap=50, draws=20)
    loo = az.loo(result.to_arviz(generator), pointwise=True)
    assert np.isfinite(loo.elpd_loo) and loo.loo_i.shape == (len(pd.read_csv(answers)),)
    ranking = result.compare()
    assert ranking.index[0] == generator, ranking


def test_an_answers_table_is_read_by_column_name(observed, tmp_path):
    answers, _ = observed
    table = pd.read_csv(answers)
    shuffled = table[list(reversed(table.columns))].assign(extra=1.0)
    shuffled["response"] = shuffled["response"].astype(float)
    a = bodygen.fit(FIT_RESULTS, shuffled, bootstrap=10, draws=2)
    b = bodygen.fit(FIT_RESULTS, answers, bootstrap=10, draws=2, out=tmp_path / "fit")
    pd.testing.assert_frame_equal(a.tables["subjects"], b.tables["subjects"])
    assert a.out is None and b.out == tmp_path / "fit" and "recovery" not in a.tables
    with pytest.raises(ValueError, match="responses: no column stop"):
        bodygen.fit(FIT_RESULTS, table.drop(columns="stop"), bootstrap=10, draws=2)
    holey = table.copy()
    holey.loc[3, "response"] = np.nan
    with pytest.raises(ValueError, match=r"response must be a target id .* row\(s\) 3"):
        bodygen.fit(FIT_RESULTS, holey, bootstrap=10, draws=2)
    with pytest.raises(KeyError, match="its models are"):
        a.to_arviz("nope")


def test_runs_made_a_condition_at_a_time_fit_as_one(observed, tmp_path):
    answers, _ = observed
    settings = json.loads((FIT_RESULTS / "run.json").read_text())
    parts = []
    for condition in settings["experiment"]["conditions"]:
        folder = tmp_path / condition["environment"]
        (folder / "trials").mkdir(parents=True)
        own = json.loads(json.dumps(settings))
        own["experiment"]["conditions"] = [condition]
        (folder / "run.json").write_text(json.dumps(own))
        for trial in (FIT_RESULTS / "trials").glob(condition["environment"] + "-*.json"):
            (folder / "trials" / trial.name).write_bytes(trial.read_bytes())
        parts.append(folder)
    whole = bodygen.fit(FIT_RESULTS, answers, bootstrap=10, draws=2)
    apart = bodygen.fit(parts, answers, bootstrap=10, draws=2)
    pd.testing.assert_frame_equal(whole.tables["subjects"], apart.tables["subjects"])
    with pytest.raises((ValueError, bodygen.BodygenError), match="is in both"):
        bodygen.fit([parts[0], parts[0]], answers, bootstrap=10, draws=2)


def test_fit_errors_name_the_file(tmp_path):
    bad = tmp_path / "answers.csv"
    bad.write_text("subject,experiment,condition,actor,target,stop,response\ns1,fit-fixture,standing,male,3,0.5,99\n")
    with pytest.raises((ValueError, bodygen.BodygenError), match=r"(?s)answers.csv: 1 bad row.*line 2: response 99 was not shown"):
        bodygen.fit(FIT_RESULTS, bad, bootstrap=10, draws=2)


def test_the_cli_reports_usage_errors():
    with pytest.raises(ValueError, match="unrecognized subcommand|unexpected argument"):
        bodygen.cli("no-such-command")
