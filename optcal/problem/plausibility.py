"""Plausibility of an identified model (issue 11 item 5c).

Two checks, each a one-line warning (the CLI prints it on stderr and lists it in the JSON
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
  data push it further, so its value is set by the bound, not by the data.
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
                    "or a wrong robot file"}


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
                raise ProblemError(f"option '{option}': expected a positive finite number, got {value!r}")
        return cls(LENGTH_FRACTION * robot.characteristic_length() if length is None else float(length),
                   math.radians(ANGLE_DEG) if angle is None else float(angle) / robot.angle_factor)


def implausible_parameters(layout, dp, size: PlausibleSize) -> list[str]:
    """Joint parameters whose error ``dp`` ``(n,)`` (internal units) exceeds ``size``, layout order."""
    dp = np.asarray(dp, dtype=float)
    limit = np.where(layout.angle_mask, size.angle, size.length)
    joint = np.asarray(layout.joint_of) > 0
    return [layout.names[k] for k in np.flatnonzero(joint & (np.abs(dp) > limit))]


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


def plausibility_warnings(problem, result, size: PlausibleSize) -> list[str]:
    """One-line warnings of both checks (see the module docstring) for a solved ``problem``."""
    layout = problem.layout
    notes = []

    def show(names, values):
        return ", ".join(f"{n} = {values[n]:+.4g} {layout.unit_of(n)}" for n in names)

    big = implausible_parameters(layout, result.dp, size)
    if big:
        robot = layout.robot
        notes.append(f"implausible joint errors (above {size.length:.4g} {robot.length_unit} or "
                     f"{size.angle * robot.angle_factor:.4g} {robot.angle_unit}): "
                     f"{show(big, result.parameters)}; {_HINT.get(problem.kind, _HINT['reduced'])}")
    at_bound = parameters_at_bounds(problem, result.x)
    if at_bound:
        values = problem.variable_layout.by_name(result.x)
        notes.append(f"{len(at_bound)} parameter(s) at their bounds (set by the bound, not by the "
                     f"data): {show(at_bound, values)}")
    return notes
