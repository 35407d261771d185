"""Plausibility of an identified model (issue 11 item 5c).

Three checks (and :func:`redundancy_warning`), each a one-line warning (the CLI prints it on stderr and lists it in the JSON
``warnings``):

* **implausible joint errors**: an identified joint (DH/MDH) parameter error above
  :class:`PlausibleSize` - by default :data:`LENGTH_FRACTION` (2 %) of the robot's
  characteristic length ``L`` for lengths (22 mm on a FANUC LR Mate 200iD, 36 mm on a UR10e) and
  :data:`ANGLE_DEG` (2 deg) for angles; settable with ``--plausible-length`` (robot length unit)
  and ``--plausible-angle`` (robot angle unit). Manufacturing errors of a serial arm are
  millimetres and tenths of a degree; an error of several percent of the arm is a redundant
  direction that ran away, a frame absorbed by a joint, or a wrong robot file. Base and tool
  frame parameters are not checked (a measurement frame can be anywhere).
* **parameters at a bound**: a bounded parameter within ``1e-6`` (relative) of its bound: the
  data push it further, so its value is set by the bound, not by the data;
* **poorly determined joint errors**: an identifiable joint parameter whose standard deviation
  exceeds the same :class:`PlausibleSize`: the data barely separate it from others (nearly
  redundant here, e.g. joint-5 parameters and the tool offset when the tool point lies close to
  the last joint's axis), so its value is noise, however well the fit converged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ProblemError

LENGTH_FRACTION = 0.02
ANGLE_DEG = 2.0
AT_BOUND_RTOL = 1e-6
_HINT = {"full": "redundant directions move freely in full (try --formulation reduced)",
         "reduced": "a measurement frame absorbed by a joint (calibrate the frames: --base, --tool) "
                    "or a wrong robot file",
         "frames": "nearly redundant parameters (see their std) or a wrong robot file"}


@dataclass(frozen=True)
class PlausibleSize:
    """Largest plausible joint-parameter error: ``length`` (robot length unit), ``angle`` (rad)."""

    length: float
    angle: float

    @classmethod
    def for_robot(cls, robot, length: float | None = None, angle: float | None = None) -> "PlausibleSize":
        """Defaults (2 % of ``L``, 2 deg) unless given (``length`` in the robot's length unit,
        ``angle`` in its angle unit).

        Raises
        ------
        ProblemError
            A given size that is not a positive finite number.
        """
        for value, option in ((length, "--plausible-length"), (angle, "--plausible-angle")):
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ProblemError(f"option {option}: expected a positive number, got {value!r}")
        return cls(LENGTH_FRACTION * robot.characteristic_length() if length is None else float(length),
                   math.radians(ANGLE_DEG) if angle is None else float(angle) / robot.angle_factor)


def implausible_parameters(layout, dp, size: PlausibleSize) -> list[str]:
    """Joint parameters whose error ``dp`` ``(n,)`` (internal units) exceeds ``size``, layout order."""
    dp = np.asarray(dp, dtype=float)
    limit = np.where(layout.angle_mask, size.angle, size.length)
    joint = np.asarray(layout.joint_of) > 0
    return [layout.names[k] for k in np.flatnonzero(joint & (np.abs(dp) > limit))]


def poorly_determined(layout, std: dict, size: PlausibleSize) -> list[str]:
    """Joint parameters whose standard deviation ``std`` (``{name: std}``, file units) exceeds
    ``size``, layout order."""
    factors = layout.file_factors()
    out = []
    for k, name in enumerate(layout.names):
        if layout.joint_of[k] > 0 and name in std:
            limit = size.angle if layout.angle_mask[k] else size.length
            if not std[name] / factors[k] <= limit:
                out.append(name)
    return out


def parameters_at_bounds(problem, x) -> list[str]:
    """Variables of ``problem`` at (within ``1e-6`` relative of) a finite bound, ``x`` ``(n_x,)``."""
    x = np.asarray(x, dtype=float)
    names = problem.variable_layout.names
    out = []
    for k, (lo, hi) in enumerate(zip(problem.lower, problem.upper)):
        for b in (lo, hi):
            if math.isfinite(b) and abs(x[k] - b) <= AT_BOUND_RTOL * max(abs(b), 1e-300):
                out.append(names[k])
                break
    return out


def _show(layout, names, values) -> str:
    return ", ".join(f"{n} = {values[n]:+.4g} {layout.unit_of(n)}" for n in names)


def _limits(size: PlausibleSize, robot) -> str:
    return f"{size.length:.4g} {robot.length_unit} or {size.angle * robot.angle_factor:.4g} {robot.angle_unit}"


def implausible_warning(problem, result, size: PlausibleSize) -> str | None:
    """The "implausible joint errors" line of a solved ``problem`` (CSV data or a campaign:
    ``problem.to_full(result.x)`` are the errors, ``result.parameters`` their file-unit values),
    or None (a warning: the exit status does not depend on it)."""
    layout = problem.layout
    big = implausible_parameters(layout, problem.to_full(result.x), size)
    if not big:
        return None
    hint = "frames" if problem.kind == "reduced" and bool(np.any(layout.frame_mask)) else problem.kind
    return (f"implausible joint errors (above {_limits(size, layout.robot)}): "
            f"{_show(layout, big, result.parameters)}; {_HINT.get(hint, _HINT['reduced'])}")


def redundancy_warning(rows: int, rank: int, kind: str) -> str | None:
    """The warning of a fit with no redundancy: ``rows`` data rows for ``rank`` determined
    unknowns (formulation ``kind``; regularized and bounded fits have their prior too). Such a
    fit is exact whatever the data hold: its residuals check nothing and its std are the
    a-priori sigma's alone."""
    if kind in ("regularized", "bounded") or rows > rank:
        return None
    return (f"no redundancy: {rows} data rows for {rank} unknowns: the fit is exact whatever the data hold "
            f"(residuals 0, nothing checks the calibration); add rows or poses")


def plausibility_warnings(problem, result, size: PlausibleSize) -> list[str]:
    """One-line warnings of the checks (see the module docstring) for a solved ``problem``
    (:class:`~optcal.problem.CalibrationProblem` or a campaign's)."""
    layout = problem.layout
    big = implausible_warning(problem, result, size)
    notes = [big] if big else []
    limits = _limits(size, layout.robot)
    vague = poorly_determined(layout, result.std or {}, size)
    if vague:
        notes.append(f"poorly determined joint errors (std above {limits}): "
                     + ", ".join(f"{n} +- {result.std[n]:.4g} {layout.unit_of(n)}" for n in vague)
                     + "; the data barely separate them from other parameters (e.g. a tool point near "
                       "the last joint's axis): their values are noise; fix them (--fix) or add poses")
    at_bound = parameters_at_bounds(problem, result.x)
    if at_bound:
        values = problem.variable_layout.by_name(result.x)
        notes.append(f"{len(at_bound)} parameter(s) at their bounds (set by the bound, not by the "
                     f"data): {_show(layout, at_bound, values)}")
    return notes
