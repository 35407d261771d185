"""The CSV path's set-up and trust checks applied to a campaign (docs/spec.md "identify exit status").

A campaign file (:mod:`optcal.cli.campaign`) gets the checks a CSV of the same data gets, each
implemented once and called from both paths:

* the unit mix-up (:func:`optcal.problem.diagnostics.unit_ratio`, exit 2 naming the block): the
  spread of a block's measured points (position, pose, markers) against the nominal model's at
  the same joints (robot errors 0, frames at the file's, markers on the flange), and the size of
  a block's measured lengths (a ``distance``'s length, a known plane's offset) against the
  model's (its fixed points at their start);
* the far-off start (:func:`optcal.cli.identify_trust.far_start_cause`): the median raw
  residual of the observations at the start (:func:`start_error`);
* the plausibility warnings (:mod:`optcal.problem.plausibility`), warnings as for CSV data;
* residuals far above the noise (:func:`noise_doubt`), the campaign's counterpart of the CSV
  path's status ``local_minimum`` (:func:`optcal.problem.noise.far_above_noise`): a block whose
  median observation error exceeds ``NOISE_FACTOR`` times the median of its noise-only value
  (``CHI3_MEDIAN * sigma`` for a point, ``CHI1_MEDIAN * sigma`` for a scalar) when the campaign
  states a sigma, else ``LENGTH_CEILING`` of ``L``.
"""
from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..measures.fit import block_errors
from ..problem.diagnostics import unit_message, unit_ratio
from ..problem.noise import CHI3_MEDIAN, LENGTH_CEILING, NOISE_FACTOR, median
from ..problem.plausibility import plausibility_warnings, redundancy_warning

CHI1_MEDIAN = 0.6745
"""Median of ``|e|`` for ``e ~ N(0, 1)`` (a scalar observation: a distance, a plane contact)."""


def _measured_and_model(block, r):
    """``(measured, model)`` of the lengths ``block`` carries, from its raw residual ``r``
    ``(M, rows)`` (model minus measured), or None: points ``(K, 3)`` of a position, pose or
    markers block, values ``(M,)`` of a distance or a known plane."""
    seen = block.weights > 0
    if block.type.tool_reading or (block.type.point_rows and block.Y.shape[1] >= block.rows):
        width = 3 if block.type.has_rotation else block.rows
        y = block.Y[:, :width].reshape(-1, 3)
        keep = seen[:, :width].reshape(-1, 3).all(axis=1)
        return y[keep], (y + r[:, :width].reshape(-1, 3))[keep]
    column = 0 if "length" in block.spec else 3 if "known" in block.spec else None
    if column is None:
        return None
    y = block.Y[:, column]
    return y, y + r[:, 0]


def _nominal(problem) -> np.ndarray:
    """``z`` of the nominal robot: robot errors and every frame at the file's (0), markers on the
    flange (0), fixed points and planes at their start."""
    z = np.zeros(problem.n_full)
    for key, cols in problem.entity_columns.items():
        if key[0] != "marker":
            z[cols] = problem.z_start[cols]
    return z


def check_units(problem) -> None:
    """DataError naming the campaign file and the block when a block's lengths and the nominal
    model's differ by a unit factor (module docstring)."""
    robot = problem.layout.robot
    L = robot.characteristic_length()
    for block, (r, _) in zip(problem.campaign.blocks, problem.raw_blocks(_nominal(problem), jacobian=False)):
        pair = _measured_and_model(block, np.asarray(r, dtype=float))
        if pair is None or not len(pair[0]):
            continue
        measured, model = pair
        ratio = unit_ratio(model, measured, L)
        if ratio is not None:
            source = f", {block.source}" if block.source != problem.campaign.path else ""
            raise DataError(f"{problem.campaign.kind} '{problem.campaign.path}', block {block.index + 1} ({block.type.name}"
                            f"{source}): {unit_message(ratio, model, measured, robot)}; a block's 'unit:' (m or mm) "
                            f"says what its file holds")


def start_error(problem) -> float:
    """Median raw observation error (robot length unit) of the campaign at its start ``x0``."""
    errors = [e for _, e in block_errors(problem, problem.x0) if e.size]
    return median(np.concatenate(errors)) if errors else 0.0


def sigma_stated(problem) -> bool:
    """Whether the campaign states a sigma (a block's ``sigma:``, or the campaign's, not 1)."""
    return any("sigma" in b.spec or b.sigma != 1.0 for b in problem.campaign.blocks)


def noise_doubt(problem, result) -> str | None:
    """The blocks whose residuals are far above the noise (module docstring), one clause, or None."""
    robot = problem.layout.robot
    stated = sigma_stated(problem)
    far = []
    for b, e in block_errors(problem, result.x):
        if not e.size:
            continue
        point = b.type.point_rows or b.type.has_rotation
        limit = (NOISE_FACTOR * (CHI3_MEDIAN if point else CHI1_MEDIAN) * b.sigma if stated
                 else LENGTH_CEILING * robot.characteristic_length())
        med = median(e)
        if med > limit:
            far.append(f"block {b.index + 1} ({b.type.name}) median {med:.4g} {robot.length_unit}"
                       + (f" for sigma {b.sigma:.4g}" if stated else ""))
    if not far:
        return None
    why = (f"above {NOISE_FACTOR:g} x the noise of the stated sigma" if stated else
           f"above {100 * LENGTH_CEILING:g} % of the robot's length (no sigma stated)")
    return (f"residuals far {why}: {', '.join(far)}; a wrong tool or robot file, a frame not calibrated "
            f"(--base, --tool), a block in other units or a wrong basin")


def readings(problem) -> int:
    """Residual rows of ``problem`` that carry data (weight > 0: a missing cell is no reading)."""
    return int(sum(np.count_nonzero(b.weights) for b in problem.campaign.blocks))


def campaign_warnings(problem, result, size, noise: str | None) -> list[str]:
    """The warnings of a campaign fit, as the CSV path's: local minimum, redundancy, plausibility,
    and ``noise`` (:func:`noise_doubt`, computed once: it is also what makes the fit untrusted).
    Implausible joint errors stay a warning, as for CSV data: real robots have joint offsets of a
    few degrees (TIAGo Pro's arm_right_2 -2.3 deg in ``tiago_pro_sides.yaml``), which a fixed 2 deg
    line cannot tell from a runaway direction."""
    notes = [f"status local_minimum: {result.message.split('; ')[-1]}"] if result.status.value == "local_minimum" \
        else []
    notes += [w for w in (redundancy_warning(readings(problem), problem.gauges.rank, problem.kind),) if w]
    return notes + plausibility_warnings(problem, result, size) + ([noise] if noise else [])


def residual_summary(problem, result) -> dict:
    """``{rms, mean, max, n}`` of every observation's raw error (length unit), as the CSV JSON's
    ``residual`` (:func:`optcal.measures.fit.block_errors`)."""
    errors = [e for _, e in block_errors(problem, result.x) if e.size]
    e = np.concatenate(errors) if errors else np.zeros(0)
    if not e.size:
        return {"rms": 0.0, "mean": 0.0, "max": 0.0, "n": 0}
    return {"rms": float(np.sqrt(np.mean(e ** 2))), "mean": float(np.mean(e)), "max": float(np.max(e)),
            "n": int(e.size)}
