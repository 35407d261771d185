"""Numerical safety checks of a calibration problem before it is solved (issue 7 item 3).

What the data at hand can determine is compared with what the robot could determine from
well-spread poses, and gross set-up errors are caught before they become a wrong calibration:

* **unit mix-up** (:class:`~optcal.errors.DataError`): the measured positions spread more than
  20 times wider or narrower than the nominal model's at the same joints (mm data for a robot
  file in m, or the reverse);
* **joints that never move** in the data (range below 1e-6 of the joint's limits);
* **poses near one configuration**: every joint spans less than 2 % of its range;
* **rank lost to the data**: the rank of the identification Jacobian on these poses is below
  the structural rank (200 poses spread over the limits); the parameters the data cannot
  separate are named;
* **ill-conditioning**: the condition number of the scaled Jacobian of the identifiable
  columns exceeds 1e6 (standard deviations then grow by that factor over the noise);
* **rank-deficient variables** (every formulation whose variables keep redundant parameters:
  ``full``, ``regularized``, ``bounded``, ``constrained`` with too few constraints): the rank and
  condition number of the scaled Jacobian of the variables, the redundant parameters, and what
  sets their values instead of the data (:func:`rank_warning`).

Warnings are returned as one-line strings; the CLI prints them on stderr and puts them in the
JSON under ``diagnostics``.
"""
from __future__ import annotations

import numpy as np

from .. import linalg
from ..analysis.numeric import structural_identifiability
from ..errors import DataError
from .reduction import compressed_data

UNIT_RATIO = 20.0
CLUSTER_FRACTION = 0.02
FROZEN_FRACTION = 1e-6
CONDITION_LIMIT = 1e6


def _spread(points) -> float:
    """RMS distance of ``points`` ``(M, 3)`` from their centroid (invariant to a rigid motion)."""
    return float(np.sqrt(np.mean(np.sum((points - points.mean(axis=0)) ** 2, axis=1))))


def unit_ratio(model, measured, length: float) -> float | None:
    """The factor between the spread of ``measured`` and of ``model`` points ``(M, 3)`` (or values
    ``(M,)``) when it is a unit mix-up (above :data:`UNIT_RATIO` or below its inverse), else None;
    None too when the model points barely move (spread below ``1e-6 * length``)."""
    model, measured = np.asarray(model, dtype=float), np.asarray(measured, dtype=float)
    if model.ndim == 1:  # values: their size (a distance, a plane's offset), not their spread
        m, y = float(np.sqrt(np.mean(model ** 2))), float(np.sqrt(np.mean(measured ** 2)))
    else:
        m, y = _spread(model), _spread(measured)
    if not m >= 1e-6 * length:
        return None
    ratio = y / m
    return ratio if ratio > UNIT_RATIO or ratio < 1.0 / UNIT_RATIO else None


def unit_message(ratio: float, model, measured, robot) -> str:
    """The clause of a unit mix-up of :func:`unit_ratio` (after the file and field)."""
    model, measured = np.asarray(model, dtype=float), np.asarray(measured, dtype=float)
    size = _spread if model.ndim == 2 else (lambda v: float(np.sqrt(np.mean(v ** 2))))
    what = "spread" if model.ndim == 2 else "rms"
    return (f"measured {'positions' if model.ndim == 2 else 'values'} are {ratio:.3g} times the model's ({what} "
            f"{size(measured):.4g} vs {size(model):.4g} {robot.length_unit}); check the length and joint units "
            f"(robot file in {robot.length_unit}, joints in {robot.angle_unit})")


def check_units(problem) -> None:
    """Raise DataError when the measured positions and the model differ by a unit factor.

    Compares the spread of the measured points with the spread of the model's points at the
    same joints: unlike their distances from the origin, the spread does not change with an
    unknown measurement frame (a tracker 20 m away), so a calibrated base frame is no false alarm.
    The model is the file's (nominal joints and frames), not the start of the fit.
    """
    ms = problem.measurements
    # the file's robot and frames, not the start: a closed-form tool offset fitted to mm data on
    # an m robot stretches the model (tool 120 m on a UR10e) and hid the mix-up
    model = problem.predict_positions(np.zeros(problem.n_x), ms.q)
    meas = np.asarray(ms.positions)
    robot = problem.layout.robot
    ratio = unit_ratio(model, meas, robot.characteristic_length())
    if ratio is not None:
        raise DataError(f"measurement file '{ms.source}', field 'x, y, z': "
                        f"{unit_message(ratio, model, meas, robot)} and the column mapping")


def diagnose(problem) -> list[str]:
    """One-line warnings about what the data cannot determine (see the module docstring).

    Parameters
    ----------
    problem : CalibrationProblem

    Returns
    -------
    list of str
    """
    robot = problem.layout.robot
    q = problem.measurements.q
    lim = robot.joint_limits()
    span = np.maximum(lim[:, 1] - lim[:, 0], 1e-12)
    ranges = q.max(axis=0) - q.min(axis=0)
    notes = []
    frozen = [i + 1 for i in range(robot.n_joints) if ranges[i] <= FROZEN_FRACTION * span[i]]
    if frozen:
        notes.append(f"joint(s) {', '.join(map(str, frozen))} never move in the data: their axes cannot be "
                     f"located and parameters acting along them merge with others")
    if np.all(ranges < CLUSTER_FRACTION * span):
        notes.append(f"all {len(q)} poses lie near one configuration (every joint spans < "
                     f"{CLUSTER_FRACTION:.0%} of its range): the identification is ill-conditioned; spread the poses")
    data = problem.analysis
    structural = structural_identifiability(problem.layout, problem.measure)
    if data.rank < structural.rank:
        lost = [n for n in data.dropped if n not in structural.dropped]
        notes.append(f"the data determine {data.rank} of the {structural.rank} identifiable parameters "
                     f"(rank {data.rank} on these poses vs {structural.rank} on poses spread over the limits); "
                     f"not separable here: {', '.join(lost)}")
    rank_note = rank_warning(problem)
    if rank_note:
        notes.append(rank_note)
    if data.condition_number > CONDITION_LIMIT:
        notes.append(f"condition number {data.condition_number:.3g} of the scaled identifiable columns exceeds "
                     f"{CONDITION_LIMIT:.0e}: noise is amplified by that much; add or spread poses")
    return notes


_SET_BY = {
    "full": "the minimum-norm steps of gauss-newton and levenberg-marquardt add nothing along the "
            "null space (each identifiable combination is shared among its members, e.g. d2 = d3); "
            "other solvers may move them anywhere along the null space",
    "regularized": "their values come from the regularization (pulled toward 0), not from the data",
    "bounded": "their values come from the bounds and the regularization, not from the data",
    "constrained": "the constraints do not remove every redundant direction",
}


def rank_warning(problem) -> str | None:
    """The rank / condition-number warning of a formulation whose variables are rank deficient.

    The variables' scaled Jacobian on the calibration poses (the analysis' singular values) has
    rank ``r`` below the number of free directions (``n_x`` minus the equality constraints):
    its condition number is then above any limit (inf or ~1e16 and more from round-off).
    ``reduced`` and the default ``constrained`` (redundant parameters held at 0) are never
    rank deficient this way.
    """
    data = problem.analysis
    kind = problem.kind
    free = problem.n_x - int(problem.constraint_matrix.shape[0])
    if kind == "reduced" or problem.n_x != problem.layout.n or free <= data.rank:
        return None
    s = np.asarray(data.singular_values, dtype=float)
    cond = float(s[0] / s[-1]) if s.size and s[-1] > 0 else float("inf")
    redundant = ", ".join(data.dropped) if data.dropped else "-"
    return (f"formulation {kind}: rank {data.rank} of {free} free directions (condition number "
            f"{cond:.3g} > {CONDITION_LIMIT:.0e}); not determined by the data: {redundant}; "
            f"{_SET_BY.get(kind, _SET_BY['constrained'])}")


#: Entries of the weakest right singular vector named in :func:`solution_warning` (fraction of its largest).
WEAK_SHARE = 0.3


def solution_warning(problem, result) -> str | None:
    """The warning of a solution whose variables are ill-conditioned there though not at the start.

    :func:`diagnose` linearizes at the start; the fit can end where the identifiable columns
    are nearly dependent: a base/tool frame at pitch +-90 deg (roll and yaw then turn about one
    axis, gimbal lock of ``rpy``), a tool point that ends on the last joint's axis. The
    condition number of the scaled Jacobian of the free directions at the solution (the
    variables; for ``constrained`` their directions in the null space of the constraints) above
    :data:`CONDITION_LIMIT` is reported with the
    parameters of the weakest direction; their standard deviations are not meaningful.
    Formulations rank deficient by design (:func:`rank_warning`) are left to that warning.

    Returns
    -------
    str or None
    """
    if rank_warning(problem) or not problem.analysis.condition_number <= CONDITION_LIMIT:
        return None
    cs = problem.column_scales
    _, J = compressed_data(problem, result.x)  # blockwise R (same singular values and vectors as J)
    # the free directions in scaled variables (constrained: the null space of C diag(cs))
    N = (linalg.null_space(problem.constraint_matrix * cs[None, :]) if problem.has_constraints
         else np.eye(problem.n_x))
    _, s, Vt = np.linalg.svd((J * cs[None, :]) @ N, full_matrices=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    if not cond > CONDITION_LIMIT:
        return None
    weak = np.abs(N @ Vt[-1])
    names = [problem.variable_layout.names[i] for i in np.flatnonzero(weak >= WEAK_SHARE * weak.max())]
    locks = []
    robot = result.calibrated_robot()
    for label, frame in (("base", robot.base), ("tool", robot.tool)):
        if frame is not None and any(n.startswith(label + "_") for n in names):
            pitch = float(frame.rpy[1])  # radians
            if abs(abs(pitch) - np.pi / 2) < np.radians(1.0):
                locks.append(f"{label} pitch {np.degrees(pitch):+.4g} deg: roll and yaw turn about one axis")
    hint = f" ({'; '.join(locks)})" if locks else ""
    return (f"condition number {cond:.3g} at the solution (start {problem.analysis.condition_number:.3g}) "
            f"exceeds {CONDITION_LIMIT:.0e}: nearly not separable there: {', '.join(names)}{hint}; "
            f"their standard deviations are not meaningful")
