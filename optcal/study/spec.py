"""The resolved study spec (:class:`StudySpec` and its parts): everything a trial needs, in
optcal's internal units (lengths in the robot's length unit, angles in radians), frozen and
picklable, so a worker on another machine needs nothing but the spec. Built from a problem file
by :func:`optcal.study.schema.parse_problem`."""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from ..errors import ProblemError
from ..limits import MAX_TRIALS
from ..model import ParameterLayout

#: Independent random streams of a trial (index into the seed sequence, never reorder).
STREAMS = {"true_errors": 0, "calibration": 1, "validation": 2, "joint_noise": 3,
           "measurement_noise": 4, "split": 5}


@dataclass(frozen=True)
class Distribution:
    """A per-axis random distribution in internal units.

    ``uniform``: ``center +- half_width``; ``normal``: ``center + sigma * N(0, 1)``. Both
    arrays have shape ``(dim,)`` (or ``()`` for one value broadcast to every axis).
    """

    kind: str
    center: tuple
    spread: tuple

    def sample(self, rng: np.random.Generator, shape) -> np.ndarray:
        """Draws of shape ``shape`` (last axis = the distribution's axes)."""
        c, s = np.asarray(self.center, dtype=float), np.asarray(self.spread, dtype=float)
        if self.kind == "uniform":
            return c + s * rng.uniform(-1.0, 1.0, shape)
        return c + s * rng.standard_normal(shape)

    def scaled(self, factor: float) -> "Distribution":
        """The distribution with its spread times ``factor`` (noise-level sweeps)."""
        return replace(self, spread=tuple(float(v) * factor for v in np.ravel(self.spread)))

    @property
    def is_zero(self) -> bool:
        return not np.any(np.asarray(self.spread, dtype=float)) and not np.any(np.asarray(self.center, dtype=float))


@dataclass(frozen=True)
class NoiseModel:
    """Joint noise ``(N,)`` (rad or length unit per joint) and measurement noise (position
    ``(3,)`` in the robot length unit; rotation ``(3,)`` small rotation in radians, end frame)."""

    joint: Distribution | None = None
    position: Distribution | None = None
    rotation: Distribution | None = None

    def scaled(self, factor: float) -> "NoiseModel":
        return NoiseModel(*(None if d is None else d.scaled(factor)
                            for d in (self.joint, self.position, self.rotation)))


@dataclass(frozen=True)
class TrueErrors:
    """True parameter errors: fixed ``values`` ``(n,)`` (internal units) or per-parameter
    ``random`` distributions (one :class:`Distribution` per layout name, None = 0)."""

    values: tuple | None = None
    random: tuple | None = None

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        """Errors of one trial, shape ``(n,)``, internal units."""
        if self.values is not None:
            return np.asarray(self.values, dtype=float)
        return np.array([0.0 if d is None else float(d.sample(rng, (1,))[0]) for d in self.random])


@dataclass(frozen=True)
class PoseSource:
    """Where joint vectors come from.

    Attributes
    ----------
    sampler : {'uniform', 'csv', 'design'}
    count : int
    seed : int or None
        Stream seed (None: derived from the study seed).
    margin : float
        Fraction of each joint range kept free at both ends (uniform sampler).
    poses : tuple or None
        ``(M, N)`` joint values from a CSV file (internal units).
    index : str or None
        Design index (``O1`` .. ``O5``) for the design sampler.
    candidates : int
        Number of random candidate poses the design chooses from.
    vary : bool
        New poses in every trial (True) or the same poses in all trials.
    """

    sampler: str = "uniform"
    count: int = 60
    seed: int | None = None
    margin: float = 0.0
    poses: tuple | None = None
    index: str | None = None
    candidates: int = 1000
    vary: bool = True


@dataclass(frozen=True)
class Measured:
    """Measurements read from a CSV instead of simulation (internal units)."""

    q: tuple
    positions: tuple
    rotations: tuple | None
    source: str
    holdout: float = 0.25


@dataclass(frozen=True)
class GridEntry:
    """One formulation x solver combination.

    Attributes
    ----------
    label : str
        Unique label, e.g. ``'reduced/gauss-newton'``.
    formulation : str
    solver : str
    lam : float, str or None
    bounds : tuple of (name, bound) or None
        Absolute bound on each named error, robot file units.
    loss : str
    loss_scale : float
    rtol : float or None
    options : tuple of (key, value)
        Extra solver options.
    """

    label: str
    formulation: str
    solver: str
    lam: float | str | None = None
    bounds: tuple | None = None
    loss: str = "linear"
    loss_scale: float = 1.0
    rtol: float | None = None
    options: tuple = ()


@dataclass(frozen=True)
class Case:
    """One point of a sweep (``label``, noise scale, calibration pose count)."""

    label: str
    noise_scale: float = 1.0
    calibration_poses: int | None = None


@dataclass(frozen=True)
class StudySpec:
    """A validated problem file (see the module docstring), internal units throughout.

    Attributes
    ----------
    path, name, description : str
    robot : Robot
        The nominal robot (frozen; sent to workers with the spec).
    measure : {'position', 'pose'}
    base, tool : bool
        Calibrate the base / tool frame.
    true_errors : TrueErrors or None
        None with measured data.
    calibration, validation : PoseSource
    noise : NoiseModel
    grid : tuple of GridEntry
        Formulation x solver (x lambda) entries, unique labels.
    iterations : int
    tolerance : float or None
    trials, seed : int
    backend : {'casadi', 'casadi-c', 'numpy'}
        Resolved evaluation back end ('auto' in the file is resolved once, at parsing).
    cases : tuple of Case
        Sweep points (one ``'base'`` case without a sweep).
    sweep_key : {'noise_scale', 'calibration_poses'} or None
    measured : Measured or None
    figures : bool
    analysis : {'study', 'trial'}
        Redundancy analysis once per study or on every trial's calibration poses.
    history_trials : int
        Trials (the first ones) whose per-iteration validation error is recorded.
    reference : tuple of (name, value)
        Published figures to compare with (copied to results.json and the report).
    params, fix : str or None
        What is calibrated (``params: all|offsets|frames|NAME,...``, ``fix: NAME,...``,
        :meth:`ParameterLayout.select`); the true errors stay on every parameter.
    keep : tuple of str or None
        Parameters the redundancy analysis keeps first (``keep: [d1, theta1]``; default: the
        base/tool frames, then joints from the last to the first).
    document : str
        The parsed document as JSON (recorded in results.json).
    """

    path: str
    name: str
    description: str
    robot: object
    measure: str
    base: bool
    tool: bool
    true_errors: TrueErrors | None
    calibration: PoseSource
    validation: PoseSource
    noise: NoiseModel
    grid: tuple
    iterations: int
    tolerance: float | None
    trials: int
    seed: int
    backend: str
    cases: tuple
    sweep_key: str | None
    measured: Measured | None
    figures: bool
    analysis: str = "study"
    history_trials: int = 20
    reference: tuple = ()
    keep: tuple | None = None
    document: str = field(repr=False, default="{}")
    params: str = "all"
    fix: str | None = None

    @cached_property
    def layout(self) -> ParameterLayout:
        """The error parameters under study (joints, plus base/tool frames when calibrated)."""
        return ParameterLayout.for_robot(self.robot, base=self.base, tool=self.tool)

    @cached_property
    def calibration_layout(self) -> ParameterLayout:
        """The parameters identified (:attr:`layout` narrowed by ``params`` / ``fix``)."""
        if self.params == "all" and self.fix is None:
            return self.layout
        return self.layout.select(self.params, self.fix)

    @cached_property
    def fingerprint(self) -> str:
        """SHA-256 of everything that determines the results: the problem, the robot, the data,
        the settings and the seeds from which every trial's seeds derive (not the trial count,
        and no file path, so a run from another working directory has the same fingerprint)."""
        measured = None if self.measured is None else replace(self.measured, source="")
        spec = replace(self, trials=0, path="", robot=self.robot.replace(source=None), measured=measured)
        return hashlib.sha256(repr(spec).encode("utf-8")).hexdigest()

    def with_trials(self, trials: int) -> "StudySpec":
        if isinstance(trials, bool) or not isinstance(trials, int) or not 1 <= trials <= MAX_TRIALS:
            raise ProblemError(f"--trials: expected an integer from 1 to {MAX_TRIALS}, got {trials!r}")
        return replace(self, trials=int(trials))

    def stream_seed(self, stream: str) -> list[int]:
        """Entropy of ``stream`` (:data:`STREAMS`): its own seed, or ``[study seed, stream id]``."""
        own = {"calibration": self.calibration.seed, "validation": self.validation.seed}.get(stream)
        return [int(own), STREAMS[stream]] if own is not None else [int(self.seed), STREAMS[stream]]
