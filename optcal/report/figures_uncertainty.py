"""Figures of a calibration report (:mod:`optcal.report.calibration`) and the uncertainty maps.

Each function returns PNG bytes (:func:`optcal.report.plotting.png`) or None when there is
nothing to draw. Values arrive in internal units (robot length unit, radians) with the display
units (:class:`optcal.report.calibration.DisplayUnits`); axes use plain fixed-point tick labels.
"""
from __future__ import annotations

import math

import numpy as np

from ..problem.prediction import tails_text
from .plotting import axes, figure, png


def plain_ticks(ax) -> None:
    """Fixed-point tick labels (no e-notation, no offset)."""
    for axis in (ax.xaxis, ax.yaxis):
        fmt = axis.get_major_formatter()
        if hasattr(fmt, "set_scientific"):
            fmt.set_scientific(False)
            fmt.set_useOffset(False)


def plot_residuals_per_pose(before, after, units, title: str = "position error per pose") -> bytes | None:
    """Position error per pose ``(M,)`` before and after the calibration (bars), titled ``title``."""
    before, after = np.asarray(before), np.asarray(after)
    if before.size == 0:
        return None
    fig, ax = axes((8, 3.6))
    k = np.arange(1, len(after) + 1)
    ax.bar(k - 0.2, before * units.length, 0.4, label="before (nominal robot)", color="C1")
    ax.bar(k + 0.2, after * units.length, 0.4, label="after calibration", color="C0")
    ax.set_xlabel("data row")
    ax.set_ylabel(f"position error ({units.length_unit})")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    plain_ticks(ax)
    return png(fig)


def plot_residuals_vs_joints(Q, after, robot, units) -> bytes | None:
    """Position error after the calibration against each joint value (one panel per joint)."""
    Q = np.asarray(Q)
    n = Q.shape[1]
    if n == 0 or len(after) == 0:
        return None
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig = figure((2.6 * cols, 2.2 * rows))
    grid = fig.subplots(rows, cols, squeeze=False, sharey=True)
    for j in range(rows * cols):
        ax = grid[j // cols][j % cols]
        if j >= n:
            ax.set_visible(False)
            continue
        revolute = robot.joints[j].is_revolute
        f, unit = (180.0 / math.pi, "deg") if revolute else (units.length, units.length_unit)
        ax.plot(Q[:, j] * f, np.asarray(after) * units.length, "o", ms=3)
        ax.set_xlabel(f"q{j + 1} ({unit})", fontsize=7)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        plain_ticks(ax)
        if j % cols == 0:
            ax.set_ylabel(f"error ({units.length_unit})", fontsize=7)
    fig.suptitle("position error after calibration against each joint", fontsize=9)
    return png(fig)


def plot_parameters(rows) -> bytes | None:
    """Identified values with +- 2 standard deviations, one panel per unit (``rows`` from
    :func:`optcal.report.calibration.parameter_rows`)."""
    if not rows:
        return None
    by_unit = {}
    for name, v, s, u in rows:
        by_unit.setdefault(u, []).append((name, v, s))
    fig = figure((8, 2.6 * len(by_unit)))
    grid = fig.subplots(len(by_unit), 1, squeeze=False)
    for ax, (unit, items) in zip(grid[:, 0], by_unit.items()):
        x = np.arange(len(items))
        ax.errorbar(x, [v for _, v, _ in items], yerr=[2 * s for _, _, s in items], fmt="o", ms=4, capsize=3)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_xticks(x, [n for n, _, _ in items], fontsize=7, rotation=60, ha="right")
        ax.set_ylabel(f"estimate ({unit})", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
        plain_ticks(ax)
    grid[0, 0].set_title("identified values, error bars +- 2 standard deviations", fontsize=9)
    return png(fig)


def _scatter_panel(fig, ax, P, values, units, title, label, vmax=None, position_units=None):
    pu = position_units or units
    sc = ax.scatter(P[:, 0] * pu.length, P[:, 1] * pu.length, c=np.asarray(values) * units.length, s=14,
                    cmap="viridis", vmin=0.0, vmax=vmax)
    ax.set_xlabel(f"x ({pu.length_unit})", fontsize=8)
    ax.set_ylabel(f"y ({pu.length_unit})", fontsize=8)
    ax.set_title(title, fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.tick_params(labelsize=7)
    plain_ticks(ax)
    bar = fig.colorbar(sc, ax=ax, shrink=0.85)
    bar.set_label(label, fontsize=7)
    bar.ax.tick_params(labelsize=7)
    return sc


def plot_uncertainty_map(P, std, units, validation=None, calibration=None, position_units=None) -> bytes | None:
    """Predicted tool-point standard deviation over the workspace.

    Parameters
    ----------
    P : ndarray, shape ``(K, 3)``
        Tool positions of random poses in the calibration joints' ranges (measurement frame).
    std : ndarray, shape ``(K,)``
        ``sqrt(trace(J_p Cov J_p^T))`` at those poses: the calibrated model's own uncertainty.
    validation : tuple, optional
        ``(positions (V, 3), HeldOutPrediction)``: adds the held-out poses coloured by their
        predicted error RMS (noise and model error included) and by the actual error.
    calibration : ndarray, shape ``(M, 3)``, optional
        Calibration pose positions, drawn as crosses on the workspace panel.
    position_units : DisplayUnits, optional
        Units of the axes when the positions need other units than the errors (mm against um).
    """
    P, std = np.asarray(P), np.asarray(std)
    if len(P) == 0:
        return None
    panels = 1 if validation is None else 3
    fig = figure((4.4 * panels, 3.8))
    grid = fig.subplots(1, panels, squeeze=False)[0]
    _scatter_panel(fig, grid[0], P, std, units, "calibration joint ranges: predicted tool-point std\n"
                   "(model only; x: calibration poses)", f"std ({units.length_unit})",
                   position_units=position_units)
    if calibration is not None:
        C = np.asarray(calibration) * (position_units or units).length
        grid[0].plot(C[:, 0], C[:, 1], "x", color="k", ms=4, mew=0.8)
    if validation is not None:
        Pv, pred = validation
        actual = np.linalg.norm(pred.errors, axis=1)
        vmax = float(max(actual.max(), pred.predicted_std.max())) * units.length
        _scatter_panel(fig, grid[1], Pv, pred.predicted_std, units, "held-out poses: predicted error RMS",
                       f"sqrt(trace C) ({units.length_unit})", vmax, position_units)
        _scatter_panel(fig, grid[2], Pv, actual, units, "held-out poses: actual error",
                       f"|e| ({units.length_unit})", vmax, position_units)
    fig.suptitle("uncertainty map (top view, x-y of the measurement frame)", fontsize=9)
    return png(fig)


def plot_validation(pred, units) -> bytes | None:
    """Held-out position error per row against its prediction: ``|e|`` and the predicted RMS
    ``sqrt(trace C)``, with the per-row normalized error ``e^T C^-1 e`` against its 95 % limit."""
    e = np.linalg.norm(pred.errors, axis=1)
    if e.size == 0:
        return None
    fig = figure((8, 5))
    top, bottom = fig.subplots(2, 1, sharex=True)
    k = np.arange(1, len(e) + 1)
    top.bar(k, e * units.length, 0.6, label="actual |e|", color="C0")
    top.plot(k, pred.predicted_std * units.length, "_", ms=12, mew=2, color="C3", label="predicted RMS sqrt(trace C)")
    top.set_ylabel(f"position error ({units.length_unit})", fontsize=8)
    top.legend(fontsize=7)
    top.grid(axis="y", alpha=0.3)
    plain_ticks(top)
    z, s = pred.nees, pred.summary()
    r = s["radius_95"]
    bottom.bar(k, z, 0.6, color=np.where(z <= r, "C2", "C3"))
    bottom.axhline(r, ls="--", color="0.3", lw=1, label=f"95 % limit {r:.2f} ({tails_text(s['tail_dof'])})")
    bottom.set_ylabel("e^T C^-1 e", fontsize=8)
    bottom.set_xlabel("validation row", fontsize=8)
    bottom.legend(fontsize=7)
    bottom.grid(axis="y", alpha=0.3)
    plain_ticks(bottom)
    top.set_title(f"held-out errors and their prediction: {s['inside_95']} of {s['n']} inside the 95 % "
                  f"ellipsoid, mean e^T C^-1 e / 3 = {s['mean_nees_per_dof']:.2f}", fontsize=9)
    return png(fig)


def plot_error_map(P, predicted, actual, units, title, position_units=None) -> bytes | None:
    """Poses ``P`` ``(K, 3)`` (top view) coloured by the predicted position error RMS ``(K,)``
    and by the actual (held-out) error ``(K,)``, on one colour scale; ``position_units`` (default
    ``units``) for the axes when the positions need other units than the errors (mm against um)."""
    P = np.asarray(P)
    if len(P) == 0:
        return None
    fig = figure((10, 3.8))
    left, right = fig.subplots(1, 2, gridspec_kw={"wspace": 0.35})
    vmax = float(max(np.max(actual), np.max(predicted))) * units.length
    _scatter_panel(fig, left, P, predicted, units, "predicted error RMS sqrt(trace C)",
                   f"predicted ({units.length_unit})", vmax, position_units)
    _scatter_panel(fig, right, P, actual, units, "actual held-out error |e|", f"|e| ({units.length_unit})", vmax,
                   position_units)
    fig.suptitle(title, fontsize=9)
    return png(fig)
