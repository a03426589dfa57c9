"""bodygen: which object is a person reaching for?

Inverse planning of reaches (BodyGen) beside three heuristics, with the
planner's rollouts on the GPU (wgpu; a software adapter such as Mesa's
lavapipe will do). Every function is a thin layer over the Rust library: it
checks array shapes, calls the library with the GIL released, and hands back
numpy arrays or pandas tables. See ``docs/python.md`` in the repository.

    import bodygen
    scene = bodygen.Scene("standing", "male")
    reach = bodygen.synth(scene, target=8, seed=1)
    table = bodygen.infer(scene, reach["recording"], models=["distance", "linh"])
"""

from __future__ import annotations

import json
import math
import operator
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Union

import numpy as np
import pandas as pd

# Mesa's Vulkan driver asks libwayland for a display; on a headless machine
# without XDG_RUNTIME_DIR, libwayland prints a frightening error twice. An
# absolute WAYLAND_DISPLAY that does not exist makes it fail quietly (there
# was nothing to connect to anyway). The bodygen binary does the same.
if not os.environ.get("WAYLAND_DISPLAY") and not os.environ.get("XDG_RUNTIME_DIR"):
    os.environ["WAYLAND_DISPLAY"] = "/nonexistent/bodygen-headless-no-display"

from . import _bodygen
from ._bodygen import BodygenError, Model, Recording, Scene, adapter

__version__ = _bodygen.__version__

__all__ = [
    "BodygenError",
    "FitResult",
    "MODELS",
    "STOPS",
    "Model",
    "Recording",
    "Scene",
    "Stream",
    "adapter",
    "cli",
    "fit",
    "infer",
    "plan",
    "plan_defaults",
    "read_recording",
    "read_results",
    "rollout",
    "run",
    "simulate",
    "synth",
]

PathLike = Union[str, "os.PathLike[str]"]
ModelLike = Union[Model, Scene]

#: The models `infer`, `Stream` and `run` know.
MODELS = ("bodygen", "distance", "linh", "paramh")
#: The stops `bodygen infer` uses when none are given.
STOPS = (0.2, 0.35, 0.5, 0.65, 0.8)


def _whole(name: str, x: Any, least: int = 0) -> int:
    """`x` as a whole number of at least `least`, or an error naming `name`
    (a float or a string is refused, not truncated)."""
    try:
        n = operator.index(x)
    except TypeError:
        raise TypeError(f"{name}: expected a whole number, given {x!r}") from None
    if n < least:
        raise ValueError(f"{name}: expected a whole number of at least {least}, given {n}")
    return n


def _models(models: Union[str, Sequence[str]]) -> list:
    """The model names, one at least and none twice."""
    names = [models] if isinstance(models, str) else list(models)
    if not names:
        raise ValueError(f"models: give at least one of {', '.join(MODELS)}")
    twice = sorted({m for m in names if names.count(m) > 1})
    if twice:
        raise ValueError(f"models: {', '.join(twice)} given more than once")
    return names


def _model_of(model: ModelLike) -> Model:
    if isinstance(model, Scene):
        return model.model
    if isinstance(model, Model):
        return model
    raise TypeError(f"model: expected a bodygen.Model or bodygen.Scene, given {type(model).__name__}")


def _array(name: str, x: Any, ndim: int, expected: str) -> np.ndarray:
    """`x` as a C-contiguous float64 array of `ndim` axes, or a ValueError naming `name`."""
    try:
        a = np.ascontiguousarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected a float array of shape {expected}: {e}") from None
    if a.ndim != ndim:
        raise ValueError(f"{name}: expected shape {expected}, given an array of shape {a.shape}")
    return a


def simulate(model: ModelLike, ctrl: Any, initial_state: Any = None) -> Dict[str, np.ndarray]:
    """Steps `model` on the f64 CPU reference with `ctrl` (steps × nu), from
    `initial_state` (2·nv: positions then velocities; default the model's).

    Returns ``time`` (steps + 1,), ``qpos`` and ``qvel`` (steps + 1, nv) and
    ``site_xpos`` (steps + 1, sites, 3), the start included.
    """
    m = _model_of(model)
    ctrl = _array("ctrl", ctrl, 2, f"(steps, {m.nu})")
    start = None if initial_state is None else _array("initial_state", initial_state, 1, f"({2 * m.nv},)")
    return _bodygen.simulate(m, ctrl, start)


def rollout(
    model: ModelLike,
    initial_state: Any,
    control: Any,
    backend: str = "gpu",
    contacts: bool = True,
    goal: Optional[Sequence[float]] = None,
    weights: Optional[Sequence[float]] = None,
    speed_weight: Optional[float] = None,
    wrists: bool = True,
):
    """Rollouts of given controls, as ``mujoco.rollout`` hands them out.

    ``initial_state`` (n, 2·nv) or (2·nv,) for every rollout; ``control``
    (n, T, nu), held one physics step each. ``backend``: ``"gpu"`` (the
    WGSL kernel), ``"mirror"`` (its CPU mirror, the same f32 arithmetic) or
    ``"cpu"`` (the f64 reference the kernel is checked against).

    Returns ``(state, cost, wrists)``: the final states (n, 2·nv), the
    planner's cost of each rollout (n,) toward ``goal`` (default: a scene's
    target 1 reach point, else 1 m above the origin) with the planner's
    ``weights`` p1–p4 and ``speed_weight`` p5 (None from ``"cpu"``, which
    steps the physics only), and the wrists after every step (n, T, 2, 3),
    right then left, m; ``wrists=False`` leaves them out (None), which
    spares the kernel about a fifth of its time. The kernel is compiled once
    per model and reused.
    """
    m = _model_of(model)
    nv2 = 2 * m.nv
    control = _array("control", control, 3, f"(rollouts, steps, {m.nu})")
    n = control.shape[0]
    if control.shape[2] != m.nu:
        raise ValueError(f"control: expected shape ({n}, steps, {m.nu}) for {m.nu} actuators, given {control.shape}")
    state = np.asarray(initial_state, dtype=np.float64)
    if state.ndim == 1:
        state = np.broadcast_to(state, (n, state.shape[0]))
    state = _array("initial_state", state, 2, f"({n}, {nv2})")
    if state.shape != (n, nv2):
        raise ValueError(f"initial_state: expected shape ({n}, {nv2}) (nv {m.nv} positions, then velocities), given {state.shape}")
    if goal is None:
        goal = model.reach_point(1) if isinstance(model, Scene) else (0.0, 0.0, 1.0)
    goal = _array("goal", goal, 1, "(3,)")
    if goal.shape != (3,):
        raise ValueError(f"goal: expected shape (3,), given {goal.shape}")
    defaults = _bodygen.plan_defaults()
    w = defaults["weights"] if weights is None else weights
    if isinstance(w, (str, bytes)) or not hasattr(w, "__len__") or len(w) != 4:
        raise ValueError(f"weights: expected the four cost weights p1..p4, given {w!r}")
    p5 = defaults["speed_weight"] if speed_weight is None else speed_weight
    return _bodygen.rollout(
        m, state, control, backend, bool(contacts), tuple(goal), tuple(float(x) for x in w), float(p5), bool(wrists)
    )


def plan(
    scene: Scene,
    targets: Optional[Iterable[int]] = None,
    restarts: int = 1,
    value: str = "builtin",
    initial_state: Any = None,
    **config: Any,
) -> pd.DataFrame:
    """Planned reaches from the scene's neutral start (or ``initial_state``)
    to ``targets`` (default all 18), the cheapest of ``restarts`` runs each.

    ``config``: the planner's settings (``bodygen.plan_defaults()`` lists
    them; ``lambda_`` for λ). Returns the wrist paths, one row per target
    and control step, with the columns of ``bodygen plan``'s CSV;
    ``.attrs["closest"]`` holds each reach's closest approach (m) and when (s).
    """
    if isinstance(targets, (str, bytes)):
        raise TypeError(f"targets: expected target ids, given {targets!r}")
    ids = None if targets is None else [_whole("targets", t, 1) for t in targets]
    if ids is not None and not ids:
        raise ValueError("targets: give at least one target id (1-18), or None for all")
    start = None if initial_state is None else _array("initial_state", initial_state, 1, f"({2 * scene.model.nv},)")
    paths, closest = _bodygen.plan(scene, ids, config, _whole("restarts", restarts, 1), value, start)
    table = pd.DataFrame(paths)
    table.attrs["closest"] = pd.DataFrame(closest)
    return table


def plan_defaults() -> Dict[str, Any]:
    """The planner's default settings (the keywords `plan` takes)."""
    return _bodygen.plan_defaults()


def read_recording(path: PathLike, body: Optional[int] = None) -> Recording:
    """Reads a Panoptic folder (``body3DScene_*.json``; ``body``: the body id
    when several are there) or a compact CSV."""
    return _bodygen.read_recording(os.fspath(path), body)


def synth(scene: Scene, target: int, seed: int = 1, noise: float = 0.01, hand: str = "auto") -> Dict[str, Any]:
    """One human-like reach of the scene's actor to ``target`` (1–18).

    Returns ``recording`` (a Recording: the noisy keypoints), and the truth
    behind it: ``target``, ``hand``, ``goal`` (3,), ``qpos`` (frames, nv)
    and ``wrists`` (frames, 2, 3: right, then left, as ``rollout``'s), m.
    """
    return _bodygen.synth(scene, _whole("target", target, 1), _whole("seed", seed), float(noise), hand)


def infer(
    scene: Scene,
    recording: Union[Recording, PathLike],
    models: Sequence[str] = ("distance", "linh", "paramh"),
    stops: Sequence[float] = STOPS,
) -> pd.DataFrame:
    """Every model's posterior over the targets at ``stops`` (fractions of
    the recording): the columns of ``bodygen infer``'s CSV (stop, frame,
    time, model, target, probability), one row per model, stop and target.
    ``"bodygen"`` plans on the device with the shipped value."""
    if not isinstance(recording, Recording):
        recording = read_recording(recording)
    stops = [float(s) for s in stops]
    if not stops:
        raise ValueError("stops: give at least one fraction of the recording (0 to 1)")
    return pd.DataFrame(_bodygen.infer(scene, recording, _models(models), stops))


class Stream:
    """Posteriors frame by frame, as frames arrive (``bodygen stream --sync``).

    The heuristics' posteriors equal ``infer``'s at every frame; BodyGen's
    (``"bodygen"`` among ``models``: each window planned as the frame that
    completes it arrives) equal them at the frames where a window ends.

    ``push`` takes one frame: ``{"time": s, "joints": {"neck": [x, y, z] or
    [x, y, z, confidence], ...}}`` (missing joints left out), or that as a
    JSON line; it returns ``{model: probabilities of targets 1–18}``, None
    for a model that has not seen enough frames yet.
    """

    def __init__(self, scene: Scene, models: Sequence[str] = ("distance", "linh", "paramh")):
        self._stream = _bodygen.Stream(scene, _models(models))

    def push(self, frame: Union[Mapping[str, Any], str]) -> Dict[str, Optional[np.ndarray]]:
        """Takes one frame; every model's posterior after it (None: not enough frames yet)."""
        if isinstance(frame, str):
            return self._stream.push_line(frame)
        _check_finite(frame)
        return self._stream.push_line(json.dumps(frame, default=_json_number))

    @property
    def frames(self) -> int:
        """Frames taken so far."""
        return self._stream.frames


def _check_finite(frame: Mapping[str, Any]) -> None:
    """A frame's time and coordinates must be finite numbers (JSON has no NaN)."""
    def bad(x: Any) -> bool:
        try:
            return not math.isfinite(float(x))
        except (TypeError, ValueError):
            return False  # not a number: the library's parser says what is wrong

    if "time" in frame and bad(frame["time"]):
        raise ValueError(f"frame: time {frame['time']} is not finite")
    joints = frame.get("joints", {})
    if isinstance(joints, Mapping):
        for name, values in joints.items():
            for axis, x in zip(("x", "y", "z", "confidence"), np.ravel(values)):
                if bad(x):
                    raise ValueError(f"frame at {frame.get('time')} s: joint {name}: {axis} is {x}")


def _json_number(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"frame: {type(x).__name__} is not a number")


def cli(*args: str) -> None:
    """Runs ``bodygen <args>`` in this process (any subcommand), e.g.
    ``bodygen.cli("synth", "--experiment", "exp1", "--out", "stimuli")``."""
    _bodygen.cli([os.fspath(a) for a in args])


def run(
    experiment: str,
    recordings: PathLike,
    out: PathLike,
    shard: Optional[Union[str, Sequence[int]]] = None,
    progress: bool = True,
    models: Sequence[str] = MODELS,
    resume: bool = False,
    adapter: Optional[str] = None,
) -> Dict[str, Any]:
    """Runs ``experiment`` (exp1, exp2, exp3 or a TOML file) over a folder of
    recordings into the results folder ``out``, as ``bodygen run``;
    ``shard``: ``(i, n)`` or ``"i/n"`` for part i of n. Returns what was
    computed (``computed``, ``skipped``, ``dropped``, ``seconds``), the
    steps between stops (``trend``) and, with two trials or more, each
    model's cross-validated temperature (``temperatures``: model → τ) and
    where BodyGen leads every heuristic at them (``calibration``, the lines
    ``bodygen run`` prints); ``read_results(out)`` has the tables. Ctrl-C stops it within
    seconds, keeping the trials it finished (``resume=True`` goes on)."""
    if shard is None:
        shard = "1/1"
    elif not isinstance(shard, str):
        try:
            i, n = shard
        except (TypeError, ValueError):
            raise ValueError(f"shard: expected (i, n) or \"i/n\", given {shard!r}") from None
        shard = f"{_whole('shard', i, 1)}/{_whole('shard', n, 1)}"
    return _bodygen.run(
        os.fspath(experiment), os.fspath(recordings), os.fspath(out), shard, bool(progress), _models(models),
        bool(resume), adapter,
    )


def read_results(results: PathLike) -> Dict[str, pd.DataFrame]:
    """The tables of a results folder (posteriors, summary, steps, targets,
    versus, calibrated, calibrated-versus, evidence: those present), checked against its run.json and
    its trial files (tables written before a trial file was deleted are
    refused)."""
    return {name: pd.read_csv(path) for name, path in _bodygen.results_tables(os.fspath(results))}


class FitResult:
    """A fit of every model to observers' answers (``bodygen fit``).

    ``tables``: the fit's tables by name (group, crossval, subjects,
    targets, pointwise, and with the truth recovery, recovery-rates,
    parameters). ``pointwise``: every answer's log-likelihood under every
    model's training fit of its subject, the held-out answers marked.
    ``log_likelihood``: per model, (chain 1, draws, answers) bootstrap
    draws, for ``arviz.from_dict(log_likelihood=...)``; ``to_arviz(model)``
    builds that InferenceData, so ``arviz.loo`` and ``arviz.compare`` run.
    """

    #: The tables a fit writes; with the truth, also recovery, recovery-rates and parameters.
    TABLES = ("group", "crossval", "subjects", "targets", "pointwise")
    RECOVERY_TABLES = ("recovery", "recovery-rates", "parameters")

    def __init__(self, out: Optional[Path], folder: Path, raw: Dict[str, Any], with_truth: bool):
        self.out = out
        self.subjects = list(raw["subjects"])
        names = self.TABLES + (self.RECOVERY_TABLES if with_truth else ())
        self.tables = {name: pd.read_csv(folder / f"{name}.csv") for name in names}
        self._draws = raw["draws"]
        self.models = list(self._draws)

    def _model(self, model: str) -> Dict[str, np.ndarray]:
        if model not in self._draws:
            raise KeyError(f"no model {model!r} in this fit: its models are {', '.join(self.models)}")
        return self._draws[model]

    @property
    def pointwise(self) -> pd.DataFrame:
        """Every answer's log-likelihood under every model (``pointwise.csv``)."""
        return self.tables["pointwise"]

    @property
    def log_likelihood(self) -> Dict[str, np.ndarray]:
        """Per model, (chain 1, draws, answers): for ``arviz.from_dict(log_likelihood=...)``."""
        return {m: d["log_likelihood"][None].copy() for m, d in self._draws.items()}

    def draws(self, model: str) -> Dict[str, np.ndarray]:
        """The bootstrap draws of ``model``: beta and lapse (draws × subjects),
        log_likelihood (draws × answers)."""
        return self._model(model)

    def to_arviz(self, model: str):
        """ArviZ's InferenceData of ``model`` (needs arviz installed)."""
        import arviz as az

        d = self._model(model)
        return az.from_dict(
            posterior={"beta": d["beta"][None], "lapse": d["lapse"][None]},
            log_likelihood={"answer": d["log_likelihood"][None]},
            coords={"subject": self.subjects},
            dims={"beta": ["subject"], "lapse": ["subject"]},
        )

    def compare(self, **kwargs: Any) -> pd.DataFrame:
        """``arviz.compare`` over every model (by PSIS-LOO)."""
        import arviz as az

        return az.compare({m: self.to_arviz(m) for m in self.models}, **kwargs)


def fit(
    results: Union[PathLike, Sequence[PathLike]],
    responses: Union[pd.DataFrame, PathLike],
    truth: Optional[PathLike] = None,
    out: Optional[PathLike] = None,
    bootstrap: int = 1000,
    seed: int = 1,
    draws: int = 40,
) -> FitResult:
    """Fits every model of a results folder to observers' answers (a CSV or
    a DataFrame with the columns subject, experiment, condition, actor,
    target, stop, response), as ``bodygen fit``. ``results`` may be a list
    of folders where one experiment was run a part at a time (a condition
    each, say): they are read as one run. Its tables go to ``out``
    (default: a new temporary folder). ``truth`` (from ``bodygen
    observers``) adds model and parameter recovery. ``draws``: bootstrap
    refits per subject and model for the log-likelihood ArviZ takes."""
    folder = Path(tempfile.mkdtemp(prefix="bodygen-fit-")) if out is None else Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if isinstance(responses, pd.DataFrame):
            path = folder / "responses.csv"
            _answers_table(responses).to_csv(path, index=False)
            responses = path
        folders = [results] if isinstance(results, (str, os.PathLike)) else list(results)
        raw = _bodygen.fit(
            [os.fspath(r) for r in folders],
            os.fspath(responses),
            None if truth is None else os.fspath(truth),
            os.fspath(folder),
            _whole("bootstrap", bootstrap, 1),
            _whole("seed", seed),
            _whole("draws", draws, 2),
        )
        return FitResult(None if out is None else folder, folder, raw, truth is not None)
    finally:
        if out is None:
            shutil.rmtree(folder, ignore_errors=True)


#: The columns of an answers table, in the order ``bodygen fit`` reads them.
ANSWER_COLUMNS = ("subject", "experiment", "condition", "actor", "target", "stop", "response")


def _answers_table(answers: pd.DataFrame) -> pd.DataFrame:
    """The seven columns of an answers DataFrame, by name, whole numbers as
    integers; a missing column or a missing target or response is an error
    that names it."""
    if not set(ANSWER_COLUMNS) <= set(answers.columns):
        answers = answers.reset_index()
    missing = [c for c in ANSWER_COLUMNS if c not in answers.columns]
    if missing:
        raise ValueError(f"responses: no column {', '.join(missing)} (an answers table has {', '.join(ANSWER_COLUMNS)})")
    table = answers.loc[:, list(ANSWER_COLUMNS)].copy()
    for column in ("target", "response"):
        values = pd.to_numeric(table[column], errors="coerce")
        bad = values.isna() | (values != values.round())
        if bad.any():
            rows = ", ".join(str(i) for i in table.index[bad][:5])
            raise ValueError(f"responses: {column} must be a target id (a whole number); not in row(s) {rows}")
        table[column] = values.astype(int)
    return table
