"""The solver interface: :class:`Solver`, :class:`Status`, :class:`SolveOptions`, :class:`Result`.

Writing a back end
------------------
Subclass :class:`Solver`, set the class attributes and implement :meth:`Solver._solve`::

    class MySolver(Solver):
        name = "mine"                                  # registry name
        supports = frozenset({"reduced", "bounded"})   # Formulation kinds it accepts
        requires = ("somepackage",)                    # modules imported inside _solve
        STATUS_MAP = {"Solve_Succeeded": Status.CONVERGED, ...}   # native -> Status

        def _solve(self, problem, options, recorder):
            import somepackage                         # never at module import time
            x = self.start(problem, options)           # options.x0 or problem.x0
            ...                                        # per iteration:
            recorder.record(x, problem.cost(x), step_norm)
            return Solution(x, Status.CONVERGED, "step below tolerance", iterations)

:meth:`Solver.solve` (do not override) checks the formulation (``SolverError`` for an
unsupported pair or a missing module), records the start as history entry 0 (``_solve``
records one entry per iteration after it), times ``_solve``, replaces a non-finite final iterate
by the best recorded one (status ``DIVERGED``), turns ``CONVERGED`` into ``LOCAL_MINIMUM`` when
the fit is far above the measurement noise (:func:`optcal.problem.noise.far_above_noise`; the
same test for every back end), and builds the immutable :class:`Result`
(parameters by name, identifiable combinations, residual statistics, condition number,
standard deviations) with :func:`make_result`. ``_solve`` must not mutate the problem.

What a back end gets from :class:`~optcal.problem.CalibrationProblem` ``problem``:
``x0``, ``n_x``, ``residual(x, robust_weights=None)``, ``residual_and_jacobian(x, ...)``
(``(n_rows,)``, ``(n_rows, n_x)``, regularization rows included), ``data_residual_and_jacobian``,
``objective`` (1/2||r||^2), ``cost`` (robust-loss aware), ``robust_weights(x)`` (IRLS, ``(M,)``),
``lower/upper``, ``constraint_matrix`` (``C x = 0``), ``nullspace``, ``lam``,
``regularization_scaling``, ``column_scales``, ``casadi_model()`` + ``casadi_parameters(...)``
(symbolic model for nlpsol, cached by ``structure_key``), ``to_full(x)``.

Robust losses: a back end either runs IRLS itself (weights from ``problem.robust_weights(x)``
at each outer iteration, passed as ``robust_weights=``; optcal's own back ends refresh them at
every iteration) or declares ``robust = False`` and gets a ``SolverError`` for robust
formulations.
"""
from __future__ import annotations

import enum
import importlib.util
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..errors import SolverError
from ..problem.reduction import compressed_data, compressed_rows
from ..problem.statistics import (ResidualStats, combination_values, condition_number,
                                  position_error_mean, problem_residual_stats, residual_stats,
                                  standard_deviations)


class Status(enum.Enum):
    """Outcome of a solve (solver-independent). ``value`` is the JSON string."""

    CONVERGED = "converged"
    MAX_ITERATIONS = "max_iterations"
    DIVERGED = "diverged"
    SOLVER_FAILURE = "solver_failure"
    INFEASIBLE = "infeasible"
    TIME_LIMIT = "time_limit"
    LOCAL_MINIMUM = "local_minimum"
    """The solver stopped at a stationary point, but the fit is far above the measurement noise
    (:func:`optcal.problem.noise.far_above_noise`): a wrong basin or a wrong set-up."""
    ERROR = "error"
    """No solve: the problem could not be built or solved (an OptcalError), or its result was not
    finite. No back end returns it; studies record it for such a trial."""

    @property
    def ok(self) -> bool:
        return self is Status.CONVERGED


EXTRAS = {"cvxpy": "convex", "clarabel": "convex", "osqp": "convex"}
"""Optional back-end packages and the optcal extra that installs them (``pip install 'optcal[convex]'``)."""


def unavailable(solver_name: str, module: str) -> str:
    """The one-line message of a back end whose package ``module`` is not installed."""
    root = str(module).split(".")[0]
    hint = f" (pip install 'optcal[{EXTRAS[root]}]')" if root in EXTRAS else ""
    return f"solver '{solver_name}' is not available: module '{module}' is not installed{hint}"


@dataclass(frozen=True)
class SolveOptions:
    """Options common to all back ends.

    Attributes
    ----------
    max_iter : int
        Iteration limit (outer iterations for SCP / IRLS style methods).
    tol : float
        Convergence tolerance: relative cost decrease and relative step
        ``||dx|| <= tol (||x|| + tol)`` (each back end documents its test).
    x0 : array_like, shape ``(n_x,)``, optional
        Starting point (default ``problem.x0``, the nominal robot).
    validation : MeasurementSet, optional
        Held-out data; the history then records its mean position error per iteration.
    extra : mapping
        Back-end specific options (e.g. ``{'qp_solver': 'osqp'}``, ``{'method': 'lm'}``).
    """

    max_iter: int = 100
    tol: float = 1e-12
    x0: object = None
    validation: object = None
    extra: Mapping = field(default_factory=dict)

    def __post_init__(self):
        if int(self.max_iter) < 1:
            raise SolverError(f"solver option 'max_iter': expected a positive integer, got {self.max_iter!r}")
        if not (self.tol > 0 and math.isfinite(self.tol)):
            raise SolverError(f"solver option 'tol': expected a positive number, got {self.tol!r}")
        object.__setattr__(self, "extra", MappingProxyType(dict(self.extra)))

    @classmethod
    def coerce(cls, options) -> "SolveOptions":
        """``None`` -> defaults; a mapping -> ``SolveOptions(**mapping)``."""
        if options is None:
            return cls()
        if isinstance(options, cls):
            return options
        known = {f for f in cls.__dataclass_fields__}
        unknown = [k for k in options if k not in known]
        if unknown:
            raise SolverError(f"solver option '{unknown[0]}': unknown (known: {', '.join(sorted(known))})")
        return cls(**options)


@dataclass(frozen=True)
class IterationRecord:
    """One iteration: cost after it, step norm (internal units), validation mean error or None."""

    iteration: int
    cost: float
    step_norm: float
    validation_error: float | None = None

    def to_dict(self) -> dict:
        """Plain types; non-finite numbers become None (strict JSON)."""
        def fin(v):
            return v if v is not None and math.isfinite(v) else None

        return {"iteration": self.iteration, "cost": fin(self.cost), "step_norm": fin(self.step_norm),
                "validation_error": fin(self.validation_error)}


class HistoryRecorder:
    """Collects :class:`IterationRecord` s and keeps the best finite iterate (lowest cost).

    Iteration 0 is the starting point (recorded by :meth:`Solver.solve` before ``_solve``).
    """

    def __init__(self, problem, options: SolveOptions):
        self.problem = problem
        self.validation = options.validation
        self.records: list[IterationRecord] = []
        self.best_x = None
        self.best_cost = math.inf

    def record(self, x, cost: float, step_norm: float = 0.0) -> None:
        x = np.asarray(x, dtype=float)
        cost = float(cost)
        finite = all_finite(x)
        val = None
        if self.validation is not None and finite:
            val = position_error_mean(self.problem, x, self.validation)
        self.records.append(IterationRecord(len(self.records), cost, float(step_norm), val))
        if finite and math.isfinite(cost) and cost < self.best_cost:
            self.best_cost, self.best_x = cost, x.copy()

    @property
    def iterations(self) -> int:
        return max(len(self.records) - 1, 0)


@dataclass(frozen=True)
class Solution:
    """What :meth:`Solver._solve` returns.

    Attributes
    ----------
    x : ndarray, shape ``(n_x,)``
    status : Status
    reason : str
        Human-readable reason (native status text included where useful).
    iterations : int, optional
        Default: the number of recorded iterations.
    stats : mapping
        Back-end specific numbers (native status, evaluations, ...).
    evaluated : tuple or None
        Optional ``problem.residual_and_jacobian(x)`` (unit IRLS weights) at this very ``x``, to
        spare :func:`make_result` one evaluation.
    """

    x: np.ndarray
    status: Status
    reason: str
    iterations: int | None = None
    stats: Mapping = field(default_factory=dict)
    evaluated: tuple | None = None


def _ro(a):
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Result:
    """Immutable outcome of one identification.

    Attributes
    ----------
    solver, formulation, measure : str
    status : Status
    reason : str
    x : ndarray, shape ``(n_x,)``
        Variables at the solution (internal units).
    dp : ndarray, shape ``(n,)``
        Identified errors of the whole layout (internal units).
    layout : ParameterLayout
    parameters : mapping
        ``{name: identified error}`` in the robot file's units (SPEC section 2).
    combinations : mapping
        ``{kept name: identifiable value}`` (file units) of the redundancy analysis.
    std : mapping
        (property, computed on first access) ``{kept name: standard deviation}`` (file units) from the Gauss-Newton covariance on the
        identifiable subspace; empty when not defined.
    iterations : int
    history : tuple of IterationRecord
    cost : float
        ``problem.cost(x)``.
    residual : ResidualStats
        On the calibration data.
    validation : ResidualStats or None
        On the validation data, when given.
    time_s : float
        Wall time of the solver run (``_solve``).
    condition_number : float
        (property, computed on first access) Of the column-scaled data Jacobian at the solution (inf when rank deficient).
    lam : float
        Tikhonov weight used (0 when none).
    stats : mapping
        Back-end specific.
    """

    solver: str
    formulation: str
    measure: str
    status: Status
    reason: str
    x: np.ndarray
    dp: np.ndarray
    layout: object
    parameters: Mapping
    combinations: Mapping
    iterations: int
    history: tuple
    cost: float
    residual: ResidualStats
    validation: ResidualStats | None
    time_s: float
    lam: float = 0.0
    stats: Mapping = field(default_factory=dict)
    diagnostics: "Deferred" = field(default=None, repr=False)

    @property
    def std(self) -> Mapping:
        return self.diagnostics.get("std")

    @property
    def condition_number(self) -> float:
        return self.diagnostics.get("condition_number")

    @property
    def converged(self) -> bool:
        return self.status is Status.CONVERGED

    def calibrated_robot(self):
        """The robot with the identified errors (``layout.apply(dp)``)."""
        return self.layout.apply(self.dp)

    def __repr__(self) -> str:
        """A few lines: status, iterations, cost and residual, parameter counts (never the arrays)."""
        res = self.residual
        unit = getattr(getattr(self.layout, "robot", None), "length_unit", "")
        rot = "" if res.rotation_rms is None else f", rotation rms {res.rotation_rms:.4g}"
        free = len(self.combinations) or len(self.x)
        return (f"<Result {self.solver} / {self.formulation} ({self.measure}): {self.status.value} after "
                f"{self.iterations} iterations\n"
                f"  cost {self.cost:.4g}; residual on {res.n} poses: position rms {res.rms:.4g} {unit}, "
                f"max {res.max:.4g}{rot}\n"
                f"  {len(self.dp)} parameters, {len(self.x)} variables, {free} identifiable; "
                f"reason: {self.reason}>")

    def to_json(self) -> dict:
        """The SPEC section 4 ``optcal identify`` JSON (plain types; non-finite -> None)."""
        def fin(v):
            return v if v is not None and math.isfinite(v) else None

        return {
            "converged": self.converged, "status": self.status.value, "reason": self.reason,
            "iterations": self.iterations, "solver": self.solver, "formulation": self.formulation,
            "measure": self.measure, "lambda": self.lam,
            "parameters": dict(self.parameters), "combinations": dict(self.combinations),
            "std": dict(self.std), "residual": self.residual.to_dict(),
            "validation": None if self.validation is None else self.validation.to_dict(),
            "cost": fin(self.cost), "time_s": self.time_s, "condition_number": fin(self.condition_number),
            "history": [h.to_dict() for h in self.history],
        }


def make_result(problem, solver_name: str, solution: Solution, recorder: HistoryRecorder,
                time_s: float, validation=None) -> Result:
    """Build the :class:`Result` of ``solution`` (statistics computed here, once)."""
    x = np.asarray(solution.x, dtype=float)
    status, reason = solution.status, solution.reason
    evaluated = solution.evaluated
    if not np.all(np.isfinite(x)):
        cost = math.nan
    elif evaluated is not None and not problem.formulation.is_robust:
        cost = 0.5 * float(evaluated[0] @ evaluated[0])
    else:
        cost = problem.cost(x)
    if not math.isfinite(cost):
        if recorder.best_x is None:
            x = np.asarray(problem.x0, dtype=float)
        else:
            x = recorder.best_x
        status = Status.DIVERGED
        reason = f"{reason}; non-finite iterate, best iterate returned"
        evaluated = None
        cost = problem.cost(x)
    dp = problem.to_full(x)
    layout = problem.layout
    if evaluated is not None and all_finite(*evaluated):
        # full rows, or the blockwise-reduced pair (optcal.problem.reduction)
        n_d = problem.n_data if len(evaluated[0]) == problem.n_rows else compressed_rows(problem)
        data_pair = (np.array(evaluated[0][:n_d]), np.array(evaluated[1][:n_d]))
    else:
        data_pair = None
    from ..problem.noise import far_above_noise, per_pose_errors

    # one evaluation for the noise check and the residual statistics (pose data: own statistics)
    errors = per_pose_errors(problem, x) if status is Status.CONVERGED or problem.measure != "pose" else None
    if status is Status.CONVERGED:
        why = far_above_noise(problem, x, errors)
        if why is not None:
            status, reason = Status.LOCAL_MINIMUM, f"{reason}; {why}"
    res = problem_residual_stats(problem, x, None if errors is None else errors[0])
    val = (residual_stats(layout, dp, validation, rotations=problem.measure == "pose"
                          and validation.rotations is not None) if validation is not None else None)
    return Result(
        solver=solver_name, formulation=problem.kind, measure=problem.measure, status=status,
        reason=reason, x=_ro(x), dp=_ro(dp), layout=layout,
        parameters=MappingProxyType(problem.parameters_file_units(dp)),
        combinations=MappingProxyType(combination_values(problem, x)),
        iterations=int(recorder.iterations if solution.iterations is None else solution.iterations),
        history=tuple(recorder.records), cost=float(cost), residual=res, validation=val,
        time_s=float(time_s), lam=float(problem.lam), stats=MappingProxyType(dict(solution.stats)),
        diagnostics=Deferred(_diagnostics, problem, x, data_pair))


def _diagnostics(problem, x, data_pair) -> dict:
    """The covariance-based standard deviations and the condition number at ``x``, from the
    solver's last data residual and Jacobian ``data_pair`` (or evaluated afresh when None)."""
    r, J = compressed_data(problem, x) if data_pair is None else data_pair
    return {"std": MappingProxyType(standard_deviations(problem, x, r, J)),
            "condition_number": condition_number(problem, J)}


class Deferred:
    """Values computed by ``compute(*args)`` on the first :meth:`get`, once (a :class:`Result`'s
    statistics that only some callers read: an identification computes them when it reports them,
    a Monte Carlo trial never does). Pickling computes them first."""

    def __init__(self, compute, *args):
        self._compute, self._args, self._values = compute, args, None

    def _force(self) -> dict:
        if self._values is None:
            self._values = self._compute(*self._args)
            self._compute, self._args = None, ()
        return self._values

    def get(self, key):
        return self._force()[key]

    def __getstate__(self):
        return {"_values": self._force(), "_compute": None, "_args": ()}


class ScaledSpace:
    """Unconstrained, column-scaled coordinates ``z`` of a problem: ``x = N z``.

    Without constraints ``N = diag(column_scales)`` (``z`` in length-equivalent units: angles
    times ``L``). With ``C x = 0``, ``N = diag(s) null(C diag(s))`` (an orthonormal null-space
    basis in scaled units), so every ``x = N z`` is feasible. Used by optcal's own back ends;
    ``J_z = J N`` is the scaled Jacobian on which rank decisions are made.

    Parameters
    ----------
    problem : CalibrationProblem
    """

    def __init__(self, problem):
        import scipy.linalg

        s = problem.column_scales
        self.problem = problem
        self._scales = None
        if problem.has_constraints:
            self.N = s[:, None] * scipy.linalg.null_space(problem.constraint_matrix * s[None, :])
        else:
            self.N = np.diag(s)
            self._scales = s
        self.n_z = self.N.shape[1]

    def x(self, z) -> np.ndarray:
        """``(n_z,) -> (n_x,)``."""
        if self._scales is not None:
            return self._scales * z
        return self.N @ z

    def z(self, x) -> np.ndarray:
        """Least-squares coordinates of ``x`` (exact for feasible ``x``), ``(n_x,) -> (n_z,)``."""
        if self._scales is not None:
            return np.asarray(x, dtype=float) / self._scales
        return np.linalg.lstsq(self.N, np.asarray(x, dtype=float), rcond=None)[0]

    def residual(self, z, robust_weights=None) -> np.ndarray:
        return self.problem.residual(self.x(z), robust_weights)

    def residual_and_jacobian(self, z, robust_weights=None):
        """``r (n_rows,)`` and ``J N (n_rows, n_z)``."""
        r, J = self.problem.residual_and_jacobian(self.x(z), robust_weights)
        return r, (J * self._scales[None, :] if self._scales is not None else J @ self.N)

    def reduced_residual_and_jacobian(self, z, robust_weights=None):
        """The blockwise-reduced ``r_c``, ``J_c N`` (:mod:`optcal.problem.reduction`): same norm,
        normal equations and least-squares steps as :meth:`residual_and_jacobian`, a few rows."""
        r, J = self.problem.reduced_residual_and_jacobian(self.x(z), robust_weights)
        return r, (J * self._scales[None, :] if self._scales is not None else J @ self.N)

    def unscale_jacobian(self, Jz):
        """``J`` with respect to ``x`` from ``J_z = J N`` (no constraints only), else None."""
        return Jz / self._scales[None, :] if self._scales is not None else None

    def bounds(self):
        """Bounds on ``z`` (``(n_z,)`` each); only without constraints (else +-inf)."""
        if self.problem.has_constraints:
            return np.full(self.n_z, -np.inf), np.full(self.n_z, np.inf)
        s = self.problem.column_scales
        return self.problem.lower / s, self.problem.upper / s


def all_finite(*arrays) -> bool:
    """True when every entry of every array is finite (one reduction per array: a NaN or an
    infinity makes the sum non-finite; so would an overflow of the sum, which is equally unusable)."""
    for a in arrays:
        total = a.sum() if isinstance(a, np.ndarray) else np.sum(a)  # the method: no dispatch layer
        if not math.isfinite(float(total)):
            return False
    return True


def small_step(step, x, tol: float) -> bool:
    """The relative step test ``||step|| <= tol (||x|| + tol)``."""
    return float(np.linalg.norm(step)) <= tol * (float(np.linalg.norm(x)) + tol)


def iteration_cost(problem, x, r) -> float:
    """The formulation's cost at ``x`` given the residual ``r`` evaluated there with unit IRLS
    weights (reused for the linear loss, recomputed for robust losses)."""
    if problem.formulation.is_robust:
        return problem.cost(x)
    return 0.5 * float(r @ r)


class Solver:
    """Base class of the solver back ends (see the module docstring).

    Class attributes
    ----------------
    name : str
    supports : frozenset of str
        Formulation kinds accepted.
    requires : tuple of str
        Python modules the back end imports (inside its methods).
    robust : bool
        Whether robust losses (IRLS) are supported.
    STATUS_MAP : dict
        Native status -> :class:`Status`.
    """

    name: str = ""
    supports: frozenset = frozenset()
    OPTIONS: dict = {}
    """Extra options (``SolveOptions.extra``) the back end reads: ``{key: (default, choices or
    type)}`` (:func:`parse_extra`); every other key is refused."""
    requires: tuple = ()
    robust: bool = True
    STATUS_MAP: dict = {}

    @classmethod
    def declared_options(cls) -> dict:
        """Every extra option the back end reads (:attr:`OPTIONS`, and the common and QP options
        of the convex back ends), ``{key: (default, choices or type)}``."""
        return {**getattr(cls, "COMMON_OPTIONS", {}), **getattr(cls, "QP_OPTIONS", {}), **cls.OPTIONS}

    @classmethod
    def missing_modules(cls) -> list[str]:
        """Required modules that cannot be imported."""
        return [m for m in cls.requires if importlib.util.find_spec(m) is None]

    @classmethod
    def available(cls) -> bool:
        return not cls.missing_modules()

    def map_status(self, native, default: Status = Status.SOLVER_FAILURE) -> Status:
        """:data:`STATUS_MAP` lookup with a default."""
        return self.STATUS_MAP.get(native, default)

    def check(self, problem) -> None:
        """Raise :class:`SolverError` when this back end cannot run ``problem``."""
        kind = problem.kind
        if kind not in self.supports:
            raise SolverError(f"solver '{self.name}' does not support the {kind} formulation "
                              f"(supported: {', '.join(sorted(self.supports))})")
        if problem.formulation.is_robust and not self.robust:
            raise SolverError(f"solver '{self.name}' does not support robust losses "
                              f"(loss '{problem.formulation.loss}')")
        missing = self.missing_modules()
        if missing:
            raise SolverError(unavailable(self.name, missing[0]))

    def solve(self, problem, options=None) -> Result:
        """Identify the errors of ``problem``; never mutates it.

        Parameters
        ----------
        problem : CalibrationProblem
        options : SolveOptions or mapping, optional

        Returns
        -------
        Result
        """
        opts = SolveOptions.coerce(options)
        parse_extra(self.name, opts.extra, self.declared_options())  # unknown keys, bad values: one line
        self.check(problem)
        recorder = HistoryRecorder(problem, opts)
        x0 = self.start(problem, opts)
        recorder.record(x0, problem.cost(x0), 0.0)
        start = time.perf_counter()
        solution = self._solve(problem, opts, recorder)
        elapsed = time.perf_counter() - start
        return make_result(problem, self.name, solution, recorder, elapsed, opts.validation)

    def start(self, problem, options: SolveOptions) -> np.ndarray:
        """Starting point ``(n_x,)``: ``options.x0`` or ``problem.x0`` (checked)."""
        if options.x0 is None:
            return np.array(problem.x0, dtype=float)
        x0 = np.asarray(options.x0, dtype=float).reshape(-1)
        if x0.shape != (problem.n_x,) or not np.all(np.isfinite(x0)):
            raise SolverError(f"solver option 'x0': expected {problem.n_x} finite values, got shape {x0.shape}")
        return x0.copy()

    def _solve(self, problem, options: SolveOptions, recorder: HistoryRecorder) -> Solution:
        raise NotImplementedError


def parse_extra(solver_name: str, extra, allowed: dict) -> dict:
    """Validate back-end options ``extra`` against ``allowed`` ``{key: (default, choices or type)}``.

    A ``None`` default means "computed by the back end" and is returned as None when not given.

    Returns
    -------
    dict
        Every allowed key with its value (default where not given).

    Raises
    ------
    SolverError
        Unknown key, value not among the choices, or not convertible to the type.
    """
    unknown = sorted(k for k in extra if k not in allowed)
    if unknown:
        raise SolverError(f"solver '{solver_name}', option '{unknown[0]}': unknown (known: "
                          f"{', '.join(sorted(allowed))})")
    out = {}
    for key, (default, kind) in allowed.items():
        value = extra.get(key, default)
        if value is None and default is None:  # "computed by the back end"
            pass
        elif isinstance(kind, tuple):
            if value not in kind:
                raise SolverError(f"solver '{solver_name}', option '{key}': expected one of "
                                  f"{', '.join(map(str, kind))}, got {value!r}")
        else:
            try:
                value = kind(value)
            except (TypeError, ValueError):
                raise SolverError(f"solver '{solver_name}', option '{key}': expected a "
                                  f"{kind.__name__}, got {value!r}") from None
            if kind is float and not (np.isfinite(value) and value > 0):
                raise SolverError(f"solver '{solver_name}', option '{key}': expected a positive "
                                  f"number, got {value!r}")
        out[key] = value
    return out
