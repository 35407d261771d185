"""``optcal identify ... --report DIR``: ``DIR/report.md`` and ``DIR/figures/*.png`` of one calibration.

What a reader signs a calibration off with: the residuals before (nominal robot, start frames)
and after, per pose and against each joint; the identified values with their standard deviations
(:mod:`optcal.problem.uncertainty`), the correlations above 0.9 and the directions the data do not
determine; the predicted tool-point standard deviation over the workspace (uncertainty map); and,
with ``--validate``, the held-out errors beside their prediction (:mod:`optcal.problem.prediction`).
Lengths in mm or um, angles in deg or mdeg (:class:`DisplayUnits`), fixed-point numbers only.
The set is written through :class:`optcal.output_set.OutputSet` (staged, then swapped in).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..problem.noise import per_pose_errors
from ..measurement_types.registry import rotation_rows
from ..problem.prediction import tails_text
from ..io_atomic import write_text_atomic
from ..output_set import OutputSet
from .figures_uncertainty import (plot_parameters, plot_residuals_per_pose, plot_residuals_vs_joints,
                                  plot_uncertainty_map, plot_validation)
from . import units
from .output import FIGURE_DIR, drawn, write_pngs
from .tables import markdown_table

REPORT_FILES = ("report.md",)
REPORT_FOLDERS = (FIGURE_DIR,)
MAP_POSES = 400
"""Random poses of the workspace uncertainty map (:func:`map_poses`)."""


def map_poses(Q, count: int = MAP_POSES, seed: int = 0) -> np.ndarray:
    """Joints ``(count, N)`` uniform in the box of the calibration joints ``Q`` ``(M, N)`` (each
    joint between its smallest and largest calibration value, fixed seed): the workspace the
    data covers, where a prediction is an interpolation."""
    Q = np.asarray(Q, dtype=float)
    lo, hi = Q.min(axis=0), Q.max(axis=0)
    return lo + (hi - lo) * np.random.default_rng(seed).random((count, Q.shape[1]))


@dataclass(frozen=True)
class DisplayUnits:
    """Factors from internal units (robot length unit, radians) to the report's units."""

    length: float
    length_unit: str
    angle: float
    angle_unit: str

    @classmethod
    def choose(cls, robot, lengths=(), angles=()) -> "DisplayUnits":
        """mm (um when every length shown is below 1 mm) and deg (mdeg when every angle is below
        0.1 deg); ``lengths`` in the robot length unit, ``angles`` in radians."""
        return cls.for_unit(robot.length_unit, lengths, angles)

    @classmethod
    def for_unit(cls, length_unit: str, lengths=(), angles=()) -> "DisplayUnits":
        """:meth:`choose` for a robot length unit ``length_unit`` ('m', 'mm', 'cm', other)."""
        a = units.angle_unit(list(angles), "rad", by="max")
        if length_unit not in units.METRES:
            return cls(1.0, length_unit, a.factor, a.name)
        d = units.length_unit(list(lengths), length_unit, by="max", table=units.WHOLE_MM)
        return cls(d.factor, d.name, a.factor, a.name)


def fixed(v, spread=None, digits: int = 3) -> str:
    """``v`` in fixed point: as many decimals as ``spread`` needs for 2 significant digits (else
    ``digits`` significant digits), at most 6; ``-`` for None / non-finite."""
    if v is None or not math.isfinite(v):
        return "-"
    ref = abs(spread) if spread is not None and math.isfinite(spread) and spread > 0 else abs(v)
    if ref == 0:
        return "0"
    keep = 2 if spread is not None and spread > 0 else digits
    decimals = min(6, max(0, keep - 1 - int(math.floor(math.log10(ref)))))
    return f"{v:.{decimals}f}"


def _residual_table(before, after, units, rotation) -> str:
    rows = []
    for label, (pos, rot) in (("before (nominal robot, start frames)", before), ("after calibration", after)):
        row = [label] + [fixed(f(pos) * units.length) for f in (rms, np.mean, np.max)]
        if rotation:
            row += [fixed(f(rot) * units.angle) for f in (rms, np.mean, np.max)]
        rows.append(row)
    head = ["residual", f"position RMS ({units.length_unit})", "mean", "max"]
    if rotation:
        head += [f"rotation RMS ({units.angle_unit})", "mean", "max"]
    return markdown_table(head, rows)


def rms(e) -> float:
    return float(np.sqrt(np.mean(np.asarray(e) ** 2)))


def parameter_rows(problem, result, units) -> list:
    """``[(name, value, std, unit)]`` of the identifiable combinations in display units."""
    names, cov = result.combination_covariance()
    vals = problem.analysis.combination @ np.asarray(result.dp)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    angle = problem.layout.angle_mask[problem.kept_indices]
    out = []
    for n, v, s, a in zip(names, vals, std, angle):
        f, u = (units.angle, units.angle_unit) if a else (units.length, units.length_unit)
        out.append((n, float(v) * f, float(s) * f, u))
    return out


def parameter_table(rows) -> str:
    return markdown_table(["identified value", "estimate", "std", "unit", "|estimate| / std"],
                          [[n, fixed(v, s), fixed(s, s), u, fixed(abs(v) / s, None, 2) if s > 0 else "-"]
                           for n, v, s, u in rows], ["l", "r", "r", "l", "r"])


def _uncertainty_lines(problem, result, units) -> list:
    unc = result.uncertainty
    robot = problem.layout.robot
    sig = unc.sigma
    noise = [f"position {fixed(sig['position'] * units.length)} {units.length_unit}"] if "position" in sig else []
    if "rotation" in sig:
        noise.append(f"rotation {fixed(sig['rotation'] * units.angle)} {units.angle_unit}")
    if "whitened" in sig:
        noise.append(f"variance factor {fixed(sig['whitened'] ** 2)} of the file's covariances")
    lines = [f"- estimator: {unc.method}",
             f"- noise ({unc.source}, per component): {', '.join(noise)}; redundancy "
             + ", ".join(f"{k} {fixed(v, None, 3)}" for k, v in unc.redundancy.items()),
             f"- model error (linearized leave-one-out, added to every prediction): "
             f"{fixed(unc.model_error * units.length)} {units.length_unit} per component",
             f"- {unc.rank} determined directions, condition number {fixed(unc.condition_number, None, 3)} "
             f"(column-scaled)"]
    if unc.not_determined:
        lines.append(f"- not determined by the data ({len(unc.not_determined)}, file units of {robot.name}): "
                     + "; ".join(f"`{d}`" for d in unc.not_determined))
    if unc.fixed:
        lines.append(f"- at an active bound, held fixed: {', '.join(unc.fixed)}")
    return lines


def _correlation_lines(result) -> list:
    names, cov = result.combination_covariance()
    return correlation_lines(result.uncertainty, result.layout.robot, names, cov)


def correlation_lines(unc, robot, names, cov) -> list:
    """Markdown lines of the pairs of ``names`` correlated above 0.9 under ``cov``."""
    from_unc = unc.to_dict(robot, names, cov)["correlations"]
    if not from_unc:
        return ["No pair of identified values is correlated above 0.9."]
    return ["Correlations above 0.9 (pairs the data separate poorly):", "",
            markdown_table(["a", "b", "r"], [[c["a"], c["b"], fixed(c["r"], None, 3)] for c in from_unc])]


def calibration_figures(problem, result, validation, prediction, units, punits) -> dict:
    """``{file name: PNG bytes or None}`` of the report's figures (``units`` of the residuals,
    ``punits`` of the parameters)."""
    robot = problem.layout.robot
    before = per_pose_errors(problem, problem.x0)[0]
    after = per_pose_errors(problem, result.x)[0]
    Q = np.asarray(problem.measurements.q)
    rows = parameter_rows(problem, result, punits)
    Qmap = map_poses(Q)
    P = problem.predict_positions(result.x, Qmap)
    std_map = np.sqrt(np.trace(result.predicted_position_covariance(Qmap, model_error=0.0, noise=False),
                               axis1=1, axis2=2))
    val = None
    if prediction is not None:
        val = (problem.predict_positions(result.x, np.asarray(validation.q)), prediction)
    return {"residuals_per_pose.png": plot_residuals_per_pose(before, after, units),
            "residuals_vs_joints.png": plot_residuals_vs_joints(Q, after, robot, units),
            "parameters.png": plot_parameters(rows),
            "uncertainty_map.png": plot_uncertainty_map(P, std_map, units, val,
                                                        problem.predict_positions(result.x, Q)),
            "validation_errors.png": None if prediction is None else plot_validation(prediction, units)}


def render_calibration_report(problem, result, data_name, validation, prediction, figures, units,
                              punits) -> str:
    """``report.md`` of one calibration (module docstring; ``units`` of the residuals and noise,
    ``punits`` of the parameters)."""
    robot = problem.layout.robot
    rot = rotation_rows(problem.measure)
    before, after = per_pose_errors(problem, problem.x0), per_pose_errors(problem, result.x)
    lines = [f"# Calibration of {robot.name} from `{data_name}`", "",
             f"- {problem.n_poses} poses, {problem.measure} data; formulation "
             f"{problem.formulation.describe()}, solver {result.solver}, status **{result.status.value}** "
             f"({result.reason}), {result.iterations} iterations",
             f"- {len(result.dp)} parameters, {len(result.x)} variables, {problem.analysis.rank} identifiable", "",
             "## Residuals", "", _residual_table(before, after, units, rot), "",
             "## Identified values and their uncertainty", "",
             "Standard deviations of the identifiable combinations (for the reduced formulation the "
             "variables themselves), from the covariance of the formulation's estimator:", "",
             *_uncertainty_lines(problem, result, units), "", parameter_table(parameter_rows(problem, result, punits)),
             "", *_correlation_lines(result), ""]
    if prediction is not None:
        lines += validation_lines(np.linalg.norm(prediction.errors, axis=1), units, "poses", prediction.summary())
    return "\n".join(lines + figure_lines(figures))


def validation_lines(errors, units, what: str = "poses", coverage=None) -> list:
    """The report's ``## Held-out validation`` section: RMS and max of the held-out errors ``errors``
    ``(K,)`` (robot length unit; ``what`` they are per), and with ``coverage`` (a
    :meth:`HeldOutPrediction.summary` dict) how many the predicted 95 % ellipsoids hold."""
    e = np.asarray(errors, dtype=float) * units.length
    line = (f"{e.size} held-out {what}: position error RMS {fixed(rms(e)) if e.size else '-'} {units.length_unit}, "
            f"max {fixed(float(e.max())) if e.size else '-'} {units.length_unit}.")
    if coverage is not None:
        s = coverage
        line += (f" Inside the predicted 95 % ellipsoid (e^T C^-1 e <= {s['radius_95']:.3f}, "
                 f"{tails_text(s['tail_dof'])}): {s['inside_95']} of {s['n']} ({fixed(100 * s['coverage'], None, 3)} %, "
                 f"calibrated: 95 %); mean e^T C^-1 e / 3 = {fixed(s['mean_nees_per_dof'], None, 3)} (calibrated: 1).")
    return ["## Held-out validation", "", line, ""]


def check_report_folder(outdir, inputs) -> None:
    """ProblemError (one line) when ``outdir`` cannot take the report (before any work)."""
    OutputSet(outdir, inputs, REPORT_FILES, REPORT_FOLDERS)


def write_calibration_report(outdir, problem, result, data_name, validation=None, prediction=None,
                             inputs=()) -> dict:
    """Write ``OUTDIR/report.md`` and ``OUTDIR/figures/*.png`` as one set; returns their paths."""
    robot = problem.layout.robot
    rows = parameter_rows(problem, result, DisplayUnits(1.0, "", 1.0, ""))
    angle = [problem.layout.angle_mask[problem.layout.index(n)] for n, *_ in rows]
    punits = DisplayUnits.choose(robot, [abs(v) + s for (n, v, s, u), a in zip(rows, angle) if not a] or [1.0],
                                 [abs(v) + s for (n, v, s, u), a in zip(rows, angle) if a] or [1.0])
    pos, rot = per_pose_errors(problem, result.x)
    units = DisplayUnits.choose(robot, [float(np.max(pos))], [1.0] if rot is None else [float(np.max(rot))])
    pngs = calibration_figures(problem, result, validation, prediction, units, punits)
    text = render_calibration_report(problem, result, data_name, validation, prediction, drawn(pngs), units,
                                     punits)
    return write_report_set(outdir, inputs, text, pngs)


def figure_lines(names) -> list:
    """The report's ``## Figures`` section for the figure files ``names``."""
    lines = ["## Figures", ""]
    for name in names:
        lines += [f"![{name}]({FIGURE_DIR}/{name})", ""]
    return lines


def write_report_set(outdir, inputs, text: str, pngs) -> dict:
    """``OUTDIR/report.md`` (``text``) and ``OUTDIR/figures/*.png`` (``pngs``: name -> bytes or
    None) as one set (staged, then swapped in); returns their paths."""
    with OutputSet(outdir, inputs, REPORT_FILES, REPORT_FOLDERS) as out:
        stage = out.start()
        write_pngs(stage / FIGURE_DIR, pngs)
        write_text_atomic(stage / "report.md", text)
        out.commit()
    return {"report": str(out.outdir / "report.md"),
            "figures": [str(out.outdir / FIGURE_DIR / n) for n in drawn(pngs)]}
