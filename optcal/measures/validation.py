"""A calibrated robot judged on another campaign, and a campaign fit's residuals per observation.

:func:`validate_on_campaign` holds the robot (its errors and frames) and fits only the other
campaign's nuisance unknowns (its fixed points, planes, marker offsets: a new placement of a
socket tool is new points), then reports the residual statistics per block, for the nominal and
the calibrated robot alike; with pivot blocks also MUKCa's consistency figures
(:func:`optcal.measures.consistency.pivot_consistency`). A block without nuisance (a tracker in the
same measurement frame) is a plain held-out check.

:func:`residual_rows` is the ``--residuals`` table of a campaign fit: one line per observation.
"""
from __future__ import annotations

import numpy as np

from ..io_atomic import write_text_atomic
from ..model.layout import ParameterLayout
from .consistency import pivot_consistency
from .fit import block_errors, block_statistics, fit_campaign
from .problem import CampaignProblem


def held_fit(robot, campaign, max_iter: int = 100) -> dict:
    """Fit only ``campaign``'s nuisance with ``robot`` held: ``{status, fitted, nuisance, blocks, pivot}``;
    ``blocks`` as :func:`optcal.measures.fit.block_statistics` with ``errors``, the raw error of every
    seen observation (:func:`optcal.measures.fit.block_errors`, robot length unit)."""
    layout = ParameterLayout.for_robot(robot)
    problem = CampaignProblem(layout, campaign, hold_robot=True)
    x, status = problem.x0, "converged"
    if problem.n_x:
        res = fit_campaign(problem, "levenberg-marquardt", {"max_iter": max_iter})
        x, status = res.x, res.status.value
    errors = block_errors(problem, x)  # per seen observation, for the report's per-row figure
    out = {"status": status, "fitted": list(problem.variable_names), "nuisance": problem.nuisance(x),
           "blocks": [{**stats, "errors": e.tolist()} for stats, (_, e) in zip(block_statistics(problem, x), errors)]}
    if any(b.type.name == "pivot" for b in campaign.blocks):
        out["pivot"] = pivot_consistency(layout, np.zeros(layout.n), campaign)
    return out


def validate_on_campaign(nominal, calibrated, campaign, max_iter: int = 100) -> dict:
    """The ``validation`` JSON of ``identify ... --validate OTHER``: the held fits of the
    ``nominal`` and ``calibrated`` robots on ``campaign`` (robot length unit)."""
    return {"campaign": str(campaign.path), "held": "the robot's errors and frames; only the campaign's "
                                                   "nuisance unknowns are fitted",
            "nominal": held_fit(nominal, campaign, max_iter), "calibrated": held_fit(calibrated, campaign, max_iter)}


def residual_rows(problem, x) -> tuple[list, list]:
    """``(columns, rows)`` of the per-observation residual table at ``x``: ``block``, ``type``,
    ``row`` (1-based in its file), ``error`` (norm of the seen raw residual rows; a pose's
    position part), ``robust_weight`` (1 for the linear loss), then ``r1 .. rK`` (raw rows, robot
    length unit or radians, empty where missing or beyond the block's rows)."""
    width = max(b.rows for b in problem.campaign.blocks)
    weights = problem.robust_weights(x)
    out, o = [], 0
    for b, r in zip(problem.campaign.blocks, problem.raw_residuals(x)):
        seen = b.weights > 0
        part = r[:, :3] if b.type.has_rotation else r
        err = np.linalg.norm(np.where(seen[:, : part.shape[1]], part, 0.0), axis=1)
        for i in range(b.n_obs):
            cells = [repr(float(v)) if s else "" for v, s in zip(r[i], seen[i])] + [""] * (width - b.rows)
            out.append([str(b.index + 1), b.type.name, str(i + 1), repr(float(err[i])), repr(float(weights[o])),
                        *cells])
            o += 1
    return ["block", "type", "row", "error", "robust_weight"] + [f"r{k}" for k in range(1, width + 1)], out


def down_weighted_rows(problem, x) -> list[dict]:
    """Observations a robust loss counts less than the rest (whitened norm above the loss scale),
    ``[{"block", "row"}]`` (1-based, as the residual file numbers them); [] for the linear loss."""
    f = problem.formulation
    if not f.is_robust:
        return []
    norms = problem.pose_norms(problem.data_residual(x))
    out = []
    for b, o0 in zip(problem.campaign.blocks, problem._obs_start):
        out += [{"block": b.index + 1, "row": int(i) + 1} for i in np.flatnonzero(norms[o0: o0 + b.n_obs] > f.loss_scale)]
    return out


def write_residuals(path, problem, x) -> None:
    """:func:`residual_rows` as CSV, atomically."""
    cols, rows = residual_rows(problem, x)
    write_text_atomic(path, "\n".join([",".join(cols)] + [",".join(r) for r in rows]) + "\n")
