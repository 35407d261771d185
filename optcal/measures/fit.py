"""Solving a campaign and its result: parameters, nuisance, gauges, per-block residuals.

:func:`fit_campaign` runs one of the least-squares back ends of :mod:`optcal.solvers` on a
:class:`~optcal.measures.problem.CampaignProblem` through the interface every back end uses
(``Solver._solve``: the same iterations, the same stopping tests), then evaluates the result:
residual statistics per block (raw, robot length unit), the nuisance estimates, the gauges and
the redundant entries, the calibrated robot.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..solvers.history import HistoryRecorder
from ..solvers.registry import get_solver
from ..solvers.status import SolveOptions, Status, parse_extra
from ..problem.robust import data_loss_scale
from ..problem.uncertainty import predicted_position_covariance
from ..measurement_types.plane import normal_of
from .uncertainty import campaign_predictor, campaign_std, campaign_uncertainty



@dataclass(frozen=True)
class CampaignResult:
    """The outcome of :func:`fit_campaign` (internal units unless a field says otherwise)."""

    status: Status
    message: str
    iterations: int
    solver: str
    x: np.ndarray
    z: np.ndarray
    parameters: dict      # robot and frame errors by name, robot file units
    nuisance: dict        # nuisance estimates by name (length unit; tilts dimensionless)
    planes: dict          # {plane: {'normal': [3], 'offset': d}}
    gauges: list          # words
    robot_redundancies: list  # redundancies among the robot's own parameters, words
    redundant: list       # entries held at their start
    blocks: list          # per block: {'block', 'type', 'rows', 'rms', 'max'} (raw, length unit)
    cost: float
    layout: object
    uncertainty: object = None   # Uncertainty of x (optcal.measures.uncertainty), None if not finite
    std: dict = None             # {variable: standard deviation}, file units (a session frame too; nuisance: length)
    predictor: tuple = None      # (PositionPredictor, robot part of the Uncertainty)
    formulation: str = "reduced"  # the formulation's label (kind, lambda, bounds, loss)
    lam: float = 0.0             # the Tikhonov weight used (regularized, bounded)

    def calibrated_robot(self):
        """The robot with the fitted errors (base/tool frames written when calibrated)."""
        return self.layout.apply(self.z[: self.layout.n])

    def predicted_position_covariance(self, Q, model_error=None, noise: bool = True):
        """Covariance ``(K, 3, 3)`` of a tool point measured at joints ``Q`` ``(K, N)`` against the
        calibrated robot's (length unit squared): parameter covariance ``+`` the pooled noise of the
        tool-point blocks (``noise``) ``+ model_error^2 I``
        (:func:`optcal.problem.uncertainty.predicted_position_covariance`)."""
        pred, unc = self.predictor
        return predicted_position_covariance(pred, unc, Q, model_error=model_error, noise=noise)

    @property
    def converged(self) -> bool:
        return self.status is Status.CONVERGED

    def to_json(self) -> dict:
        return {"status": self.status.value, "message": self.message, "iterations": self.iterations,
                "solver": self.solver, "measure": "campaign", "formulation": self.formulation, "lambda": self.lam,
                "parameters": self.parameters,
                "nuisance": self.nuisance, "planes": self.planes, "gauges": self.gauges,
                "robot_redundancies": self.robot_redundancies, "redundant": self.redundant, "blocks": self.blocks, "cost": self.cost,
                "std": dict(self.std or {}),
                "uncertainty": (self.uncertainty.to_dict(self.layout.robot, self.uncertainty.names,
                                                         self.uncertainty.cov)
                                if self.uncertainty is not None else None)}


def block_errors(problem, x) -> list:
    """Raw residual size of every block's seen observations at ``x``, ``[(Block, e (k,))]``:
    points (position, pivot, markers) the norm per observed point, pose the position part's norm
    per row, scalars (distance, plane) the absolute value per row (length unit). A point with
    missing cells counts with the norm of the cells it has (weight > 0); one with none is left out."""
    out = []
    for b, r in zip(problem.campaign.blocks, problem.raw_residuals(x)):
        seen = b.weights > 0
        if b.type.point_rows and seen.all():  # nothing missing: no masks
            e = np.linalg.norm(r.reshape(len(r), -1, 3), axis=2).reshape(-1)
        elif b.type.point_rows:
            e = np.linalg.norm(np.where(seen, r, 0.0).reshape(len(r), -1, 3), axis=2)[seen.reshape(len(r), -1, 3).any(axis=2)]
        elif b.type.has_rotation:
            e = np.linalg.norm(np.where(seen[:, :3], r[:, :3], 0.0), axis=1)[seen[:, :3].any(axis=1)]
        else:
            e = np.abs(r[seen])
        out.append((b, e))
    return out


def block_statistics(problem, x) -> list[dict]:
    """Raw residual summary of every block at ``x``: rows, RMS and max of :func:`block_errors`."""
    return [{"block": b.index + 1, "type": b.type.name, "rows": int(b.n_obs),
             "rms": float(np.sqrt(np.mean(e ** 2))) if e.size else 0.0,
             "max": float(np.max(e)) if e.size else 0.0} for b, e in block_errors(problem, x)]


def campaign_loss_scale(problem, x) -> float:
    """A robust-loss scale from the observation norms of a fit at ``x`` (as for CSV data,
    :func:`optcal.problem.robust.data_loss_scale`), with the rows per observation of the
    campaign's most numerous observations (3 for points, 1 for plane contacts, 6 for poses)."""
    rows = np.concatenate([np.full(b.n_obs, b.rows) for b in problem.campaign.blocks])
    return data_loss_scale(problem.pose_norms(problem.data_residual(x)), int(np.bincount(rows).argmax()))[0]


def fit_campaign(problem, solver: str = "levenberg-marquardt", options=None) -> CampaignResult:
    """Solve ``problem`` with ``solver``, any registered back end that supports its formulation
    (and its robust loss), as for CSV data.

    Raises
    ------
    SolverError
        An unknown or unavailable solver, one that does not support the formulation or the loss,
        or a bad extra option.
    """
    opts = SolveOptions.coerce(options)
    back = get_solver(solver)
    parse_extra(back.name, opts.extra, back.declared_options())
    back.check(problem)
    recorder = HistoryRecorder(problem, opts)
    recorder.start(back.start(problem, opts))
    sol = back._solve(problem, opts, recorder)
    x = np.asarray(sol.x, dtype=float)
    status = sol.status
    if not np.all(np.isfinite(x)):
        x, status = problem.x0, Status.DIVERGED
    z = problem.full(x)
    layout = problem.layout
    dp = z[: layout.n]
    planes = {}
    for key, ent in problem.campaign.entities.items():
        if ent.kind == "plane":
            v = z[problem.entity_columns[key]]
            planes[ent.name] = {"normal": normal_of(v, ent.frame).tolist(), "offset": float(v[2])}
    unc = campaign_uncertainty(problem, x) if status is not Status.DIVERGED else None
    extra = ({"uncertainty": unc, "std": campaign_std(problem, unc), "predictor": campaign_predictor(problem, x, unc)}
             if unc is not None else {})
    return CampaignResult(status, sol.reason, int(sol.iterations or 0), solver, x, z,
                          layout.by_name(dp), problem.nuisance(x), planes, problem.gauges.words, problem.gauges.robot_redundancies,
                          problem.gauges.redundant, block_statistics(problem, x), float(problem.cost(x)),
                          layout, **extra, formulation=problem.formulation.describe(), lam=float(problem.lam))
