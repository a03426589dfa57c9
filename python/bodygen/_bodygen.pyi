"""Type stubs of the compiled half of bodygen (python/src/lib.rs). Use the
functions of the `bodygen` package itself: they check shapes and build the
pandas tables."""

import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

PathLike = Union[str, "os.PathLike[str]"]

__version__: str

class BodygenError(RuntimeError):
    """An error of the bodygen library: its message says what, where, and what to do."""

class Model:
    """A rigid-body model from MJCF (the actor alone, or a scene's composition)."""

    @staticmethod
    def from_mjcf(path: PathLike) -> Model:
        """Loads an MJCF file."""
    @property
    def name(self) -> str: ...
    @property
    def nv(self) -> int:
        """Degrees of freedom (one per joint)."""
    @property
    def nu(self) -> int:
        """Actuators."""
    @property
    def timestep(self) -> float:
        """The physics step, s."""
    @property
    def joints(self) -> List[str]: ...
    @property
    def actuators(self) -> List[str]: ...
    @property
    def sites(self) -> List[str]: ...
    @property
    def bodies(self) -> List[str]: ...
    @property
    def warnings(self) -> List[str]:
        """What the MJCF loader ignored or changed, in words."""
    @property
    def initial_state(self) -> npt.NDArray[np.float64]:
        """(2·nv,): each joint at its ref, then zero velocities."""
    @property
    def ctrlrange(self) -> npt.NDArray[np.float64]:
        """(nu, 2): each actuator's control range; ±inf where unlimited."""

class Scene:
    """An actor placed in an environment, with its 18 targets."""

    def __init__(self, environment: PathLike = "standing", actor: PathLike = "male") -> None:
        """Built-in names (standing, sitting, obstacle; male, female, ...) or MJCF paths."""
    @property
    def environment(self) -> str: ...
    @property
    def actor(self) -> str: ...
    @property
    def model(self) -> Model:
        """The composed model (actor and world)."""
    @property
    def targets(self) -> npt.NDArray[np.float64]:
        """(18, 3) target positions, m; row i is target i + 1."""
    def reach_point(self, i: int) -> npt.NDArray[np.float64]:
        """(3,): where the wrist ends a reach to target i (1-18), m."""

class Recording:
    """A recording of one body: 19 keypoints per frame."""

    @property
    def source(self) -> Path:
        """Where it was read from (for a synthetic reach, a description)."""
    @property
    def joints(self) -> List[str]:
        """The keypoints' names, in the order of the arrays' second axis."""
    @property
    def times(self) -> npt.NDArray[np.float64]:
        """(frames,) seconds."""
    @property
    def frame_numbers(self) -> npt.NDArray[np.uint64]: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """(frames, 19, 3), m; NaN where missing."""
    @property
    def confidence(self) -> npt.NDArray[np.float64]:
        """(frames, 19); NaN where missing."""
    @property
    def duration(self) -> float:
        """Seconds from the first frame to the last."""
    def report(self) -> str:
        """What is missing, in words."""
    def write_compact(self, path: PathLike) -> None:
        """Writes the compact CSV."""
    def write_panoptic(self, dir: PathLike) -> None:
        """Writes a Panoptic folder of body3DScene_*.json files."""
    def __len__(self) -> int: ...

class Stream:
    def __init__(self, scene: Scene, models: Sequence[str] = ("distance", "linh", "paramh")) -> None: ...
    def push_line(self, line: str) -> Dict[str, Optional[npt.NDArray[np.float64]]]:
        """Takes one frame as a JSON line; every model's posterior after it."""
    @property
    def frames(self) -> int: ...

def adapter() -> str:
    """The adapter device work runs on, described (opens it)."""

def simulate(
    model: Model, ctrl: npt.NDArray[np.float64], initial_state: Optional[npt.NDArray[np.float64]]
) -> Dict[str, npt.NDArray[np.float64]]: ...
def rollout(
    model: Model,
    initial_state: npt.NDArray[np.float64],
    control: npt.NDArray[np.float64],
    backend: str,
    contacts: bool,
    goal: Tuple[float, float, float],
    weights: Tuple[float, float, float, float],
    speed_weight: float,
    wrists: bool,
) -> Tuple[npt.NDArray[np.float64], Optional[npt.NDArray[np.float64]], Optional[npt.NDArray[np.float64]]]: ...
def plan(
    scene: Scene,
    targets: Optional[List[int]],
    config: Optional[Dict[str, Any]],
    restarts: int,
    value: str,
    initial_state: Optional[npt.NDArray[np.float64]] = None,
) -> Tuple[Dict[str, Any], Dict[str, Any]]: ...
def plan_defaults() -> Dict[str, Any]: ...
def read_recording(path: PathLike, body: Optional[int] = None) -> Recording: ...
def synth(scene: Scene, target: int, seed: int, noise: float, hand: str) -> Dict[str, Any]: ...
def infer(scene: Scene, recording: Recording, models: List[str], stops: List[float]) -> Dict[str, Any]: ...
def cli(args: List[str]) -> None: ...
def run(
    experiment: str,
    recordings: str,
    out: str,
    shard: str,
    progress: bool,
    models: List[str],
    resume: bool,
    adapter: Optional[str],
) -> Dict[str, Any]: ...
def results_tables(dir: str) -> List[Tuple[str, str]]: ...
def fit(
    results: List[str],
    responses: str,
    truth: Optional[str],
    out: str,
    bootstrap: int,
    seed: int,
    draws: int,
) -> Dict[str, Any]: ...
