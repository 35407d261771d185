"""``optcal identify ROBOT CAMPAIGN.yaml --report DIR``: the calibration report of a campaign.

The pieces of the CSV report (:mod:`optcal.report.calibration`: display units, tables, figures,
the staged output set) on a campaign's result (:class:`~optcal.measures.fit.CampaignResult`):

* residuals per **block** before (the nominal robot, every nuisance unknown and frame at its
  closed-form start) and after, raw, in the block's own measure (:func:`optcal.measures.fit.block_errors`:
  a point's distance for pivot / position / markers rows, ``|n . p - d|`` for a plane row,
  ``||c_a - c_b|| - length`` for a distance), with the figure of every observation before and
  after and the after-residuals against each joint (rows with joints);
* the identified values with their standard deviations (:mod:`optcal.measures.uncertainty`):
  robot errors and the nuisance (socket centres, planes, marker offsets) alike, correlations
  above 0.9, and the gauges and other directions the campaign does not determine, in words;
* the uncertainty map: the predicted tool-point standard deviation ``sqrt(trace(J_p Cov J_p^T))``
  at joints drawn in the campaign's joint ranges, the campaign's own poses marked;
* with ``--validate``, the held-out errors (the JSON ``validation``: the robot held, the other
  campaign's nuisance fitted) per block for the nominal and the calibrated robot, their summary
  (the CSV report's section, :func:`optcal.report.calibration.validation_lines`) and the figure of
  every held-out observation; with the CSV form's ``rows`` and ``coverage`` also the predicted 95 %
  ellipsoid coverage and its figure.

Numbers are the JSON's (``blocks``, ``std``, ``gauges``) in display units (mm / um, deg / mdeg).
"""
from __future__ import annotations

import numpy as np

from ..measures.fit import block_errors
from ..problem.prediction import HeldOutPrediction
from .calibration import (DisplayUnits, correlation_lines, figure_lines, fixed, map_poses, parameter_table, rms,
                          validation_lines, write_report_set)
from .figures_uncertainty import (plot_parameters, plot_residuals_per_pose, plot_residuals_vs_joints,
                                  plot_uncertainty_map, plot_validation)
from .tables import markdown_table


def _angle_mask(problem) -> np.ndarray:
    """Which entries of ``z`` are angles (robot angles, plane tilts, session frame angles), ``(n_full,)``."""
    ents = problem.campaign.entities.values()
    return np.concatenate([problem.layout.angle_mask, [a for e in ents for a in e.angle],
                           problem.sessions.extra_angle]).astype(bool)


def campaign_parameter_rows(problem, result, units) -> list:
    """``[(name, value, std, unit)]`` of the campaign's variables (robot errors as errors from
    the nominal, nuisance as estimates) in display units; joint terms (dimensionless or per
    torque) in the robot file's units."""
    names, x = problem.variable_names, np.asarray(result.x, dtype=float)
    std = np.sqrt(np.clip(np.diag(result.uncertainty.cov), 0.0, None))
    angle, lay = _angle_mask(problem)[problem.kept], problem.layout
    term = [n in lay.names and bool(lay.term_mask[lay.index(n)]) for n in names]
    out = []
    for n, v, s, a, t in zip(names, x, std, angle, term):
        f, u = ((1.0, lay.unit_of(n)) if t else (units.angle, units.angle_unit) if a
                else (units.length, units.length_unit))
        out.append((n, float(v) * f, float(s) * f, u))
    return out


def _block_rows(problem, before, after, units) -> list:
    rows = []
    for (b, e0), (_, e1) in zip(before, after):
        what = b.spec.get("point") or b.spec.get("plane") or (" - ".join(b.spec["between"]) if "between" in b.spec
                                                               else b.spec.get("file", ""))
        rows.append([b.index + 1, b.type.name, what, b.n_obs,
                     *(fixed(f(e) * units.length) if e.size else "-" for e in (e0, e1) for f in (rms, np.max))])
    return rows


def _joint_rows(errors):
    """Joints ``(K, N)`` and errors ``(K,)`` of the blocks whose observations have joints (one per row)."""
    Q, e = [], []
    for b, err in errors:
        if b.type.needs_joints and len(err) == b.n_obs:
            Q.append(b.Q)
            e.append(err)
    return (np.vstack(Q), np.concatenate(e)) if Q else (np.zeros((0, 0)), np.zeros(0))


def campaign_figures(problem, result, before, after, units, punits) -> dict:
    """``{file name: PNG bytes or None}`` of a campaign report."""
    robot = problem.layout.robot
    e0 = np.concatenate([e for _, e in before])
    e1 = np.concatenate([e for _, e in after])
    Q, ej = _joint_rows(after)
    pngs = {"residuals_per_row.png": plot_residuals_per_pose(e0, e1, units),
            "residuals_vs_joints.png": plot_residuals_vs_joints(Q, ej, robot, units),
            "parameters.png": plot_parameters(campaign_parameter_rows(problem, result, punits)),
            "uncertainty_map.png": None}
    if len(Q) and result.predictor is not None:
        Qmap = map_poses(Q)
        P = result.predictor[0].positions_and_jacobian(Qmap)[0]
        pngs["uncertainty_map.png"] = plot_uncertainty_map(
            P, predicted_std(result, Qmap), units, calibration=result.predictor[0].positions_and_jacobian(Q)[0],
            position_units=DisplayUnits.choose(robot, [float(np.max(np.abs(P)))]))
    return pngs


def predicted_std(result, Q) -> np.ndarray:
    """``sqrt(trace(J_p Cov J_p^T))`` of the calibrated tool point at joints ``Q`` ``(K, N)``, ``(K,)``."""
    C = result.predicted_position_covariance(Q, model_error=0.0, noise=False)
    return np.sqrt(np.trace(C, axis1=1, axis2=2))


def _std_rows(problem, result, units) -> list:
    """Per block with joints: the predicted tool-point std at its rows (median, max)."""
    rows = []
    for b in problem.campaign.blocks:
        if b.type.needs_joints and result.predictor is not None:
            s = predicted_std(result, b.Q) * units.length
            rows.append([b.index + 1, b.type.name, b.n_obs, fixed(float(np.median(s))), fixed(float(np.max(s)))])
    return rows


def render_campaign_report(problem, result, data_name, before, after, figures, units, punits,
                           validation=None) -> str:
    """``report.md`` of a campaign calibration (module docstring; ``validation`` the identify JSON's)."""
    robot, unc = problem.layout.robot, result.uncertainty
    lines = [f"# Calibration of {robot.name} from {data_name}", "",
             f"- {len(problem.campaign.blocks)} blocks, {problem.n_data} residual rows; solver {result.solver}, "
             f"status **{result.status.value}** ({result.message}), {result.iterations} iterations",
             f"- {problem.n_full} unknowns ({len(problem.nuisance_names)} nuisance), {problem.n_x} determined by "
             f"the campaign and fitted", "",
             "## Residuals per block", "",
             "Raw residuals in each block's measure: a point's distance (pivot, position, markers), the "
             "position part of a pose, |n . p - d| of a plane row, the distance error of a distance block. "
             "Before: the nominal robot with every nuisance unknown at its closed-form start.", "",
             markdown_table(["block", "type", "of", "rows", f"RMS before ({units.length_unit})", "max before",
                             f"RMS after ({units.length_unit})", "max after"],
                            _block_rows(problem, before, after, units)), "",
             "## What the campaign cannot see", "",
             *([f"- gauge: {w}" for w in result.gauges] or ["- no gauge"]),
             *[f"- robot redundancy: {w}" for w in result.robot_redundancies], ""]
    if unc is not None:
        names = unc.names
        sig = ", ".join(f"{k} {fixed(v * units.length)} {units.length_unit}" for k, v in unc.sigma.items())
        lines += ["## Identified values and their uncertainty", "",
                  f"- estimator: {unc.method}",
                  f"- a-posteriori noise per block: {sig}",
                  f"- {unc.rank} determined directions, condition number {fixed(unc.condition_number, None, 3)} "
                  f"(column-scaled)", "",
                  parameter_table(campaign_parameter_rows(problem, result, punits)), "",
                  *correlation_lines(unc, robot, names, unc.cov), "",
                  "## Predicted uncertainty at the campaign's poses", "",
                  "Standard deviation of the calibrated tool point, sqrt(trace(J_p Cov J_p^T)) (the model's "
                  "own uncertainty, noise and model error left out), at each block's rows; the map figure "
                  "draws it over the campaign's joint ranges.", "",
                  markdown_table(["block", "type", "rows", f"median std ({units.length_unit})", "max std"],
                                 _std_rows(problem, result, units)), ""]
    if validation is not None:
        lines += campaign_validation_lines(validation, units)
    return "\n".join(lines + figure_lines(figures))


def _held_errors(held) -> np.ndarray:
    """The per-observation errors ``(K,)`` of a held fit of the ``validation`` JSON, every block in turn."""
    return np.concatenate([np.asarray(b.get("errors", []), dtype=float) for b in held["blocks"]] or [np.zeros(0)])


def held_out_prediction(validation) -> HeldOutPrediction | None:
    """The :class:`HeldOutPrediction` of a ``validation`` JSON that carries the CSV form's ``rows``
    (``position_error``, ``predicted_position_cov``) and ``coverage``, else None."""
    rows, cov = validation.get("rows"), validation.get("coverage")
    if not rows or not cov:
        return None
    return HeldOutPrediction(np.array([r["position_error"] for r in rows], dtype=float),
                             np.array([r["predicted_position_cov"] for r in rows], dtype=float),
                             float("inf") if cov.get("tail_dof") is None else cov["tail_dof"],
                             float("inf") if cov.get("scale_dof") is None else cov["scale_dof"])


def campaign_validation_lines(validation, units) -> list:
    """The ``## Held-out validation`` section of ``validation`` (the identify JSON's): the CSV
    report's summary of the calibrated robot's held-out errors, then the per-block table."""
    nominal, calibrated = validation["nominal"], validation["calibrated"]
    prediction = held_out_prediction(validation)
    lines = validation_lines(_held_errors(calibrated), units, "observations (calibrated robot)",
                             None if prediction is None else prediction.summary())
    rows = [[a["block"], a["type"], a["rows"], *(fixed(v * units.length) for v in (a["rms"], c["rms"], c["max"]))]
            for a, c in zip(nominal["blocks"], calibrated["blocks"])]
    return lines + [f"Validation campaign `{validation['campaign']}`; held: {validation['held']} (held fits: "
                    f"nominal {nominal['status']}, calibrated {calibrated['status']}).", "",
                    markdown_table(["block", "type", "rows", f"nominal RMS ({units.length_unit})",
                                    f"calibrated RMS ({units.length_unit})", "calibrated max"], rows), ""]


def validation_figures(validation, units) -> dict:
    """``{file name: PNG bytes or None}``: every held-out observation's error, nominal and calibrated
    robot, and with the CSV form's rows the errors against their prediction."""
    prediction = held_out_prediction(validation)
    e0, e1 = _held_errors(validation["nominal"]), _held_errors(validation["calibrated"])
    return {"validation_per_row.png": plot_residuals_per_pose(e0, e1, units, "held-out error per observation "
                                                                              "(robot held, nuisance fitted)"),
            "validation_errors.png": None if prediction is None else plot_validation(prediction, units)}


def report_parts(problem, result) -> tuple:
    """``(before, after, units, punits)``: :func:`optcal.measures.fit.block_errors` at the start
    and at the solution, the display units of the residuals and of the parameters."""
    robot = problem.layout.robot
    before, after = block_errors(problem, problem.x0), block_errors(problem, result.x)
    units = DisplayUnits.choose(robot, [float(np.max(e)) for _, e in before + after if e.size] or [1.0])
    rows = campaign_parameter_rows(problem, result, DisplayUnits(1.0, "", 1.0, "")) if result.uncertainty else []
    angle = _angle_mask(problem)[problem.kept]
    punits = DisplayUnits.choose(robot, [abs(v) + s for (_, v, s, _), a in zip(rows, angle) if not a] or [1.0],
                                 [abs(v) + s for (_, v, s, _), a in zip(rows, angle) if a] or [1.0])
    return before, after, units, punits


def write_campaign_report(outdir, problem, result, data_name, inputs=(), validation=None) -> dict:
    """Write ``OUTDIR/report.md`` and ``OUTDIR/figures/*.png`` of a campaign calibration as one set
    (``validation``: the identify JSON's, with ``--validate``)."""
    before, after, units, punits = report_parts(problem, result)
    pngs = campaign_figures(problem, result, before, after, units, punits) if result.uncertainty else {}
    if validation is not None:
        pngs.update(validation_figures(validation, units))
    names = [n for n, data in pngs.items() if data is not None]
    text = render_campaign_report(problem, result, data_name, before, after, names, units, punits, validation)
    return write_report_set(outdir, inputs, text, pngs)
