"""What a solve returns: :class:`Solution` (from a back end) and the immutable :class:`Result`.

:func:`make_result` turns a back end's :class:`Solution` into the :class:`Result` (parameters by
name, identifiable combinations, residual statistics; the covariance-based standard deviations and
the condition number are :class:`Deferred`, computed on first access).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..measurement_types.registry import rotation_rows
from ..problem.noise import far_above_noise, per_pose_errors
from ..problem.reduction import compressed_rows
from ..problem.statistics import ResidualStats, combination_values, problem_residual_stats, residual_stats
from ..problem.model_error import estimate_model_error, estimate_tail_dof, loo_position_errors
from ..problem.uncertainty import (combination_covariance, combination_std, parameter_uncertainty,
                                   predicted_position_covariance, predictor, with_model_error)
from .history import HistoryRecorder
from .status import Status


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
        ``{name: identified error}`` in the robot file's units (docs/spec.md section 2).
    combinations : mapping
        ``{kept name: identifiable value}`` (file units) of the redundancy analysis.
    std : mapping
        (property, computed on first access) ``{kept name: standard deviation}`` (file units) of
        the identifiable combinations, from :attr:`uncertainty`.
    uncertainty : Uncertainty
        (property, computed on first access) The covariance of the formulation's estimator on
        the identifiable subspace (:mod:`optcal.problem.uncertainty`).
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
        (property, computed on first access) Of the column-scaled estimator on the identifiable
        subspace at the solution (:attr:`Uncertainty.condition_number`; finite for a healthy
        rank-deficient ``full`` fit, whose redundant directions are named instead).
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
        return self.diagnostics.get("uncertainty").condition_number

    @property
    def uncertainty(self):
        return self.diagnostics.get("uncertainty")

    def combination_covariance(self):
        """``(kept names, covariance (rank, rank))`` of the identifiable combinations, internal units."""
        return self.diagnostics.get("kept"), self.diagnostics.get("kept_cov")

    def predicted_position_covariance(self, Q, model_error=None, noise: bool = True):
        """Predicted covariance ``(K, 3, 3)`` (robot length unit squared) of the position error at
        joints ``Q`` ``(K, N)`` (internal units): the parameter covariance propagated through the
        position Jacobian (frames included), plus one measurement's noise (``noise``) and
        ``model_error^2 I`` (default: the model error estimated by linearized leave-one-out on the
        calibration data, :mod:`optcal.problem.model_error`;
        :func:`optcal.problem.uncertainty.predicted_position_covariance`)."""
        return predicted_position_covariance(self.diagnostics.get("predictor"), self.uncertainty, Q,
                                             model_error, noise)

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
        """The docs/spec.md section 4 ``optcal identify`` JSON (plain types; non-finite -> None)."""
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
            "uncertainty": self.uncertainty.to_dict(self.layout.robot, *self.combination_covariance()),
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
    data_jacobian = None
    if evaluated is not None and not problem.formulation.is_robust:
        # whole rows or the blockwise-reduced pair (optcal.problem.reduction); data rows only
        n_d = problem.n_data if len(evaluated[0]) == problem.n_rows else compressed_rows(problem)
        data_jacobian = evaluated[1][:n_d]
    # one evaluation for the noise check and the residual statistics (pose data: own statistics)
    errors = per_pose_errors(problem, x) if status is Status.CONVERGED or not rotation_rows(problem.measure) else None
    if status is Status.CONVERGED:
        why = far_above_noise(problem, x, errors)
        if why is not None:
            status, reason = Status.LOCAL_MINIMUM, f"{reason}; {why}"
    res = problem_residual_stats(problem, x, None if errors is None else errors[0])
    val = (residual_stats(layout, dp, validation, rotations=rotation_rows(problem.measure)
                          and validation.rotations is not None) if validation is not None else None)
    return Result(
        solver=solver_name, formulation=problem.kind, measure=problem.measure, status=status,
        reason=reason, x=_ro(x), dp=_ro(dp), layout=layout,
        parameters=MappingProxyType(problem.parameters_file_units(dp)),
        combinations=MappingProxyType(combination_values(problem, x)),
        iterations=int(recorder.iterations if solution.iterations is None else solution.iterations),
        history=tuple(recorder.records), cost=float(cost), residual=res, validation=val,
        time_s=float(time_s), lam=float(problem.lam), stats=MappingProxyType(dict(solution.stats)),
        diagnostics=Deferred(_diagnostics, problem, x, data_jacobian))


def _diagnostics(problem, x, data_jacobian=None) -> dict:
    """The covariance of the solution ``x`` (:func:`optcal.problem.uncertainty.parameter_uncertainty`)
    with its model error and the degrees of freedom of its tails, both from the same linearized
    leave-one-out errors (:mod:`optcal.problem.model_error`; ``data_jacobian``: the solver's last
    data Jacobian at ``x``, whole or compressed, or None), the standard deviations and covariance
    of the identifiable combinations, and the predictor of positions at new joints."""
    unc = parameter_uncertainty(problem, x, data_jacobian)
    loo = loo_position_errors(problem, x, unc)
    tau = estimate_model_error(*loo)
    unc = dataclasses.replace(with_model_error(unc, tau), tail_dof=estimate_tail_dof(*loo, tau))
    kept_cov = combination_covariance(problem, unc)
    return {"uncertainty": unc, "std": MappingProxyType(combination_std(problem, unc, kept_cov)),
            "kept": tuple(problem.analysis.kept), "kept_cov": kept_cov,
            "predictor": predictor(problem, x)}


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
