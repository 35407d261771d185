"""Is the predicted position uncertainty calibrated? Coverage of held-out errors by cross-validation.

For a real-data problem file (:mod:`optcal.study.realdata_file`) and each of its models and
measures, every split of a cross-validation (leave-one-out, k-fold) fits the model on the
training poses (:func:`optcal.study.realdata_fit.fit_model`, hyper-parameters chosen on the
training poses only) and predicts each held-out pose's position error covariance ``C``
(:meth:`optcal.solvers.result.Result.predicted_position_covariance`, with and without the model
error the fit estimated from its own training poses, :mod:`optcal.problem.model_error`). With the
held-out error ``e`` (model minus measured position):

* coverage: the fraction of held-out poses with ``e^T C^-1 e <= chi2_3(0.95)`` (inside the
  predicted 95 % ellipsoid; calibrated: 0.95);
* ``mean(e^T C^-1 e) / 3`` (calibrated: 1);
* ``+ model error, t tails``: the same covariance, with the 95 % ellipsoid of the Student t whose
  degrees of freedom the fit estimated from its own leave-one-out errors
  (:func:`optcal.problem.model_error.estimate_tail_dof`, :func:`~optcal.problem.model_error.ellipsoid_radius`):
  ``e^T C^-1 e <= r_nu`` (``r_inf = chi2_3(0.95)``), the pose-to-pose spread of the error's size;
* ``+ camera noise (LR test), t tails``: in the folds whose likelihood-ratio test on the training
  poses' leave-one-out errors rejects isotropic noise (:func:`optcal.problem.row_noise.fit_camera_noise`:
  depth and lateral noise growing with the distance from the sensor, the positions read as in the
  sensor's frame), the noise and model error ``sigma^2 I + tau^2 I`` replaced by the fitted
  camera covariance; the other folds as the row above;
* ``binomial_p``: the two-sided exact binomial test of the rows inside against 0.95 (with 23
  poses a calibrated prediction has 21 or 22 inside, the 0.90-0.98 band, with probability 0.59).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import load_robot
from ..problem import CalibrationProblem, NoiseModel
from ..problem.model_error import (ellipsoid_radius, estimate_model_error, estimate_tail_dof, loo_position_errors,
                                   nees)
from ..problem.prediction import CHI2_3_95
from ..problem.row_noise import fit_camera_noise
from ..problem.uncertainty import parameter_uncertainty, predicted_position_covariance, predictor, with_model_error
from ..problem.crossval import kfold_splits, loo_splits
from .realdata_fit import START, fit_model, for_joint_side, model_robot, read_data, with_limit_margin



@dataclass(frozen=True)
class CoverageRow:
    """Calibration of the prediction of one model on one fold scheme.

    Attributes
    ----------
    data, model, measure, scheme : str
        ``scheme``: ``'loo'`` or ``'5-fold'``.
    prediction : str
        The noise (``'estimated noise'`` from the residuals, or ``'stated noise S'``), and
        ``'+ model error'`` when the estimated ``tau^2 I`` is added (``', t tails'``: inside the
        Student t's 95 % ellipsoid, ``radius``).
    n : int
        Held-out poses.
    coverage : float
        Fraction inside the predicted 95 % ellipsoid.
    nees : float
        ``mean(e^T C^-1 e) / 3``.
    rms : float
        Held-out position RMS (robot length unit).
    predicted_rms : float
        ``sqrt(mean trace C)`` (robot length unit): the RMS the prediction expects.
    model_error : float
        Median over the folds of the estimated ``tau`` (robot length unit).
    radius : float
        Median over the held-out poses of the 95 % radius of ``e^T C^-1 e`` (7.815 but with t tails).
    binomial_p : float
        Two-sided exact binomial p-value of ``round(coverage n)`` inside against 0.95 (:func:`binomial_p`).
    camera_folds : int
        Folds whose training fit selected the camera noise (``+ camera noise`` rows; else 0).
    """

    data: str
    model: str
    measure: str
    scheme: str
    prediction: str
    n: int
    coverage: float
    nees: float
    rms: float
    predicted_rms: float
    model_error: float
    radius: float = CHI2_3_95
    binomial_p: float = 1.0
    camera_folds: int = 0

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def with_stated_noise(problem, sigma_position: float):
    """The same problem with the position noise stated (a sensor's specification), not estimated."""
    return CalibrationProblem(problem.layout, problem.measurements, problem.measure, problem.formulation,
                              backend=problem.backend_name, rotation_scale=problem.rotation_scale,
                              analysis=problem.analysis, noise=NoiseModel(position=sigma_position),
                              start=problem.frame_start)


def binomial_p(k: int, n: int, p: float = 0.95) -> float:
    """Two-sided exact binomial test of ``k`` successes in ``n`` against ``p``: the probability of
    the outcomes no more likely than ``k``."""
    pmf = [math.comb(n, j) * p ** j * (1.0 - p) ** (n - j) for j in range(n + 1)]
    return float(min(1.0, sum(v for v in pmf if v <= pmf[k] * (1.0 + 1e-9))))


def _predict(problem, x, Q, positions=None) -> tuple:
    """``(C plain, C with model error, C with the camera noise if the test selects it, selected, tau,
    95 % radius of the t tails)`` at joints ``Q`` from ``problem`` at ``x`` (``positions`` ``(m,
    3)``: the training poses' measured positions in the camera's frame; None: no camera model)."""
    unc = parameter_uncertainty(problem, x)
    loo = loo_position_errors(problem, x, unc)
    tau = estimate_model_error(*loo)
    pred = predictor(problem, x)
    me = with_model_error(unc, tau)
    c1 = predicted_position_covariance(pred, unc, Q, tau)
    cam = None if positions is None or len(positions) != len(loo[0]) else \
        fit_camera_noise(loo[0], loo[1] - unc.position_noise[None], positions)
    if cam is not None and cam.selected:
        c2 = (predicted_position_covariance(pred, unc, Q, 0.0, noise=False)
              + me.scale_factor * cam.covariances(problem.predict_positions(x, Q)))
    else:
        c2 = c1
    return (predicted_position_covariance(pred, unc, Q, 0.0), c1, c2, cam is not None and cam.selected, tau,
            ellipsoid_radius(estimate_tail_dof(*loo, tau), scale_dof=me.scale_dof))


def held_out_predictions(robot, model, measure, data, splits, spec, sigmas=(None,), camera=False) -> dict:
    """``{sigma: (e (n, 3), C plain (n, 3, 3), C with model error (n, 3, 3), C with the camera noise
    where selected (n, 3, 3), camera selected per fold, tau per fold, radius (n,))}`` of a
    cross-validation (``radius``: the 95 % radius of ``e^T C^-1 e`` with the t tails of the fold's
    fit); each ``sigma`` of ``sigmas``: the position noise stated instead of
    estimated (None: estimated), all from the same fits. Each fold is fitted as
    :func:`optcal.study.realdata.evaluate_model` fits the model: with the joint terms it asks for
    (:func:`~optcal.study.realdata_fit.model_robot`) and, on link-side readings, its compliances
    held at 0 (:func:`~optcal.study.realdata_fit.for_joint_side`). ``camera``: the measured
    positions are in a camera's frame (the camera noise is tried, else ``C with the camera
    noise`` is ``C with model error``)."""
    robot = model_robot(robot, model, spec)
    model = for_joint_side(model, spec.joint_side)
    n = data.n_poses
    out = {sg: (np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), [], [], np.zeros(n))
           for sg in sigmas}
    Q, Y = np.asarray(data.q), np.asarray(data.positions)
    for s in splits:
        fit = fit_model(robot, model, measure, data.subset(s.train), spec.rotation_scale, spec.iterations,
                        spec.seed, START[spec.initial_frames])
        x = fit.result.x
        for sg, (e, c0, c1, c2, chosen, taus, radius) in out.items():
            problem = fit.problem if sg is None else with_stated_noise(fit.problem, sg)
            e[s.test] = problem.predict_positions(x, Q[s.test]) - Y[s.test]
            c0[s.test], c1[s.test], c2[s.test], sel, tau, radius[s.test] = _predict(problem, x, Q[s.test],
                                                                                  Y[s.train] if camera else None)
            taus.append(tau)
            chosen.append(sel)
    return {sg: (e, c0, c1, c2, np.asarray(chosen), np.asarray(taus), radius)
            for sg, (e, c0, c1, c2, chosen, taus, radius) in out.items()}


def _row(spec, model, measure, scheme, label, e, C, taus, radius=CHI2_3_95, camera_folds=0) -> CoverageRow:
    z = nees(e, C)
    radius = np.broadcast_to(np.asarray(radius, dtype=float), z.shape)
    inside = int(np.sum(z <= radius))
    return CoverageRow(spec.name, model.label, measure, scheme, label, len(e), inside / len(e),
                       float(np.mean(z) / 3.0), float(np.sqrt(np.mean(np.sum(e ** 2, axis=1)))),
                       float(np.sqrt(np.mean(np.trace(C, axis1=1, axis2=2)))), float(np.median(taus)),
                       float(np.median(radius)), binomial_p(inside, len(e)), int(camera_folds))


def camera_frame_rows(e, C, radius, positions) -> list:
    """Per held-out row, its error in the sensor's frame: ``[{row (1-based), distance, e_los,
    e_lateral, predicted_sd, nees, inside}]`` (``e`` ``(n, 3)`` and ``C`` ``(n, 3, 3)`` of
    :func:`held_out_predictions`, ``radius`` ``(n,)``, ``positions`` ``(n, 3)`` measured;
    ``e_los`` the component along the line of sight ``p / |p|``, ``e_lateral`` the norm of the rest
    over ``sqrt 2`` (per axis), ``predicted_sd`` ``sqrt(tr C / 3)``; lengths in the robot unit)."""
    P = np.asarray(positions, dtype=float)
    d = np.linalg.norm(P, axis=1)
    el = np.sum(e * P, axis=1) / d
    lat = np.sqrt(np.maximum(np.sum(e ** 2, axis=1) - el ** 2, 0.0) / 2.0)
    z = nees(e, C)
    return [{"row": i + 1, "distance": float(d[i]), "e_los": float(el[i]), "e_lateral": float(lat[i]),
             "predicted_sd": float(np.sqrt(np.trace(C[i]) / 3.0)), "nees": float(z[i]),
             "inside": bool(z[i] <= radius[i])}
            for i in range(len(e))]


def coverage_rows(spec, models=None, schemes=("loo", "5-fold"), sigmas=(None,), camera=False) -> list:
    """The coverage table of a parsed real-data problem file ``spec`` (:class:`RealStudySpec`).

    Parameters
    ----------
    spec : RealStudySpec
    models : sequence of str, optional
        Model labels to measure (default: all but ``frames-only`` and robust ones).
    schemes : sequence of {'loo', 'K-fold'}
    sigmas : sequence of float or None
        Position noise (robot length unit) stated instead of estimated from the residuals; None:
        estimated. Every entry is measured on the same fits.
    camera : bool
        The positions are in a camera's frame: add the rows ``+ camera noise (LR test), t tails``.

    Returns
    -------
    list of CoverageRow
    """
    robot = with_limit_margin(load_robot(spec.robot_path, spec.chain), spec.limit_margin)
    data = read_data(spec, robot)
    chosen = [m for m in spec.models if (m.label in models if models else m.loss == "linear")]
    rows = []
    for measure in spec.measures:
        for model in chosen:
            for scheme in schemes:
                splits = (loo_splits(data.n_poses) if scheme == "loo"
                          else kfold_splits(data.n_poses, int(scheme.split("-")[0]), spec.seed))
                got = held_out_predictions(robot, model, measure, data, splits, spec, sigmas, camera)
                for sg, (e, c0, c1, c2, picked, taus, radius) in got.items():
                    noise = "estimated noise" if sg is None else f"stated noise {sg:g}"
                    rows.append(_row(spec, model, measure, scheme, noise, e, c0, taus))
                    rows.append(_row(spec, model, measure, scheme, f"{noise} + model error", e, c1, taus))
                    rows.append(_row(spec, model, measure, scheme, f"{noise} + model error, t tails", e, c1, taus,
                                     radius))
                    if camera:
                        rows.append(_row(spec, model, measure, scheme, f"{noise} + camera noise (LR test), t tails",
                                         e, c2, taus, radius, int(np.sum(picked))))
    return rows
