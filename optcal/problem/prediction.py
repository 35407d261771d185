"""Predicted against actual position errors on held-out measurements (``identify --validate``).

Per held-out row ``i`` (docs/spec.md "Predicted uncertainty"): the position error ``e_i`` (calibrated
model minus measured, robot length unit) and its predicted covariance ``C_i``
(:meth:`optcal.solvers.result.Result.predicted_position_covariance`: the parameter covariance
through the position Jacobian at that pose, the estimated measurement noise and the model error).
A calibrated prediction has ``e^T C^-1 e`` with a mean of 3 and about 95 % of the rows inside the
95 % ellipsoid ``e^T C^-1 e <= r``: ``r = 7.815`` (chi-square, 3 degrees of freedom) for Gaussian
errors of a known scale, larger for the heavy tails of a Student t with the degrees of freedom ``nu`` the fit
estimated from its leave-one-out errors and for the scale estimated from the residuals (:attr:`optcal.problem.uncertainty.Uncertainty.tail_dof`,
:func:`optcal.problem.model_error.ellipsoid_radius`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model_error import CHI2_3_95, ellipsoid_radius, nees

__all__ = ["CHI2_3_95", "HeldOutPrediction", "held_out_prediction", "tails_text"]


@dataclass(frozen=True, eq=False)
class HeldOutPrediction:
    """Predicted and actual position errors on held-out measurements.

    Attributes
    ----------
    errors : ndarray, shape ``(K, 3)``
        Model minus measured position (robot length unit).
    covariances : ndarray, shape ``(K, 3, 3)``
        Predicted covariance of each error (robot length unit squared).
    tail_dof : float
        Degrees of freedom ``nu`` of the Student t tails of the errors (``inf``: Gaussian).
    scale_dof : float
        Degrees of freedom of the covariances' estimated scale
        (:attr:`optcal.problem.uncertainty.Uncertainty.scale_dof`; ``inf``: known).
    """

    errors: np.ndarray
    covariances: np.ndarray
    tail_dof: float = float("inf")
    scale_dof: float = float("inf")

    @property
    def radius(self) -> float:
        """The 95 % radius of ``e^T C^-1 e``: 7.815 for ``nu = inf`` and a known scale, larger for
        heavy tails and an estimated scale."""
        return ellipsoid_radius(self.tail_dof, scale_dof=self.scale_dof)

    @property
    def nees(self) -> np.ndarray:
        """``e_i^T C_i^-1 e_i`` ``(K,)``."""
        return nees(self.errors, self.covariances)

    @property
    def predicted_std(self) -> np.ndarray:
        """``sqrt(trace C_i)`` ``(K,)``: the RMS length the prediction expects of ``||e_i||``."""
        return np.sqrt(np.trace(self.covariances, axis1=1, axis2=2))

    def summary(self) -> dict:
        """``{n, inside_95, coverage, mean_nees_per_dof, radius_95, tail_dof, scale_dof}`` (``inside_95``:
        rows with ``nees <= radius_95``; ``tail_dof`` None for the Gaussian, ``scale_dof`` None for a
        known scale)."""
        z, r = self.nees, self.radius
        inside = int(np.sum(z <= r))
        return {"n": int(len(z)), "inside_95": inside, "coverage": inside / max(len(z), 1),
                "mean_nees_per_dof": float(np.mean(z) / 3.0) if len(z) else None, "radius_95": float(r),
                "tail_dof": float(self.tail_dof) if np.isfinite(self.tail_dof) else None,
                "scale_dof": float(self.scale_dof) if np.isfinite(self.scale_dof) else None}

    def rows(self) -> list:
        """docs/spec.md ``validation.rows``: ``[{row (1-based), position_error, predicted_position_cov, nees}]``."""
        z = self.nees
        return [{"row": i + 1, "position_error": self.errors[i].tolist(),
                 "predicted_position_cov": self.covariances[i].tolist(), "nees": float(z[i])}
                for i in range(len(z))]


def tails_text(tail_dof) -> str:
    """``'Gaussian'`` or ``'Student t tails, nu = 6.1'`` for a summary's ``tail_dof`` (None or inf: Gaussian)."""
    return ("Gaussian" if tail_dof is None or not np.isfinite(tail_dof)
            else f"Student t tails, nu = {tail_dof:.1f}")


def held_out_prediction(result, problem, measurements) -> HeldOutPrediction:
    """The :class:`HeldOutPrediction` of ``result`` (a solution of ``problem``) on ``measurements``."""
    Q = np.asarray(measurements.q)
    e = problem.predict_positions(result.x, Q) - np.asarray(measurements.positions)
    unc = result.uncertainty
    return HeldOutPrediction(e, result.predicted_position_covariance(Q), unc.tail_dof, unc.scale_dof)
