"""Coverage of the predicted tool-point covariance of a campaign calibration on held-out pivots.

Calibrate on one campaign (e.g. one MUKCa placement); on every pivot block of the held-out
campaigns, the deviation of row ``i``'s predicted tool point from its socket's centroid,

    ``e_i = p_i - p_bar``,   ``p_i = f(q_i, x)``,   ``p_bar = mean_j p_j``  (``K`` rows),

has, linearized, the covariance

    ``C_i = (J_i - J_bar) Cov(x) (J_i - J_bar)^T + (1 - 1/K) (sigma^2 + tau^2) I``

(``J_i`` the tool-point Jacobian, ``J_bar`` their mean; ``sigma`` the calibration's pooled
a-posteriori pivot noise, ``tau`` a model error): the centroid's own uncertainty is in it
exactly (the ``- J_bar`` and the ``1 - 1/K``), since the centroid is a mean of the same rows.
A calibrated prediction has 95 % of the rows inside ``e^T C^-1 e <= chi2_3(0.95)`` and
``mean e^T C^-1 e / 3 = 1``.

Two estimates of ``tau``, both from the training campaign alone:

* **leave one row out** (:func:`optcal.measures.uncertainty.pivot_loo_errors`, the hat-matrix
  identity of :mod:`optcal.problem.model_error`): a left-out row keeps its socket's configuration
  range, so it sees what the fit absorbs of the noise, not of the model error;
* **leave one placement out** (:func:`held_out_socket_errors`): refit without one placement
  (its pivot blocks and distances; with a single placement in the training campaign, one socket)
  and predict its deviations as above; ``tau`` solves
  ``mean_i e_i^T (C_i + (1 - 1/K) tau^2 I)^-1 e_i = 3`` over the left-out rows.

A uniform ``tau`` cannot express an error that grows away from the calibration configurations.
**Distance form** (``'placements, distance'``, :func:`deviation_error_forms`): each row's model
error is independent with covariance ``tau_d^2 d_i^2 I``, ``d_i`` the joint-space distance of
``q_i`` from the nearest training row (its standard deviation grows linearly with it); a
deviation from the centroid then has ``(1 - 2/K) S_i + sum_j S_j / K^2`` of it, and ``tau_d``
(length per radian) is scaled by the same placements left out, each fold against its own
training rows.

**Correlated** (``'correlated, REML'``, :mod:`optcal.study.campaign_gp`): a model error that is a
Gaussian process in the joint angles, its variance and length scale estimated with the noise by
restricted maximum likelihood from the training residuals (their correlation between nearby
configurations); the deviation covariance of a held-out socket follows from it exactly, with the
part of it the fit absorbed into the parameters.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import scipy.stats

from ..measures.campaign import Campaign, load_campaign
from ..measures.consistency import pivot_consistency
from ..measures.fit import fit_campaign
from ..measures.prior import campaign_problem
from ..measures.uncertainty import pivot_loo_errors
from ..model.robot_file import load_robot
from ..problem.model_error import estimate_model_error, nees
from .campaign_gp import CorrelatedModelError, sq_distances
from .campaign_kind import _layout as study_layout, fit_layout

LEVEL = 0.95


def deviation_and_covariance(result, Q, model_error: float = 0.0) -> tuple:
    """``(e (K, 3), C (K, 3, 3))`` of one held-out socket's rows ``Q`` ``(K, N)`` (module docstring)."""
    pred, unc = result.predictor
    P, Jp = pred.positions_and_jacobian(Q)
    K = len(P)
    e = P - P.mean(axis=0)
    Jd = Jp - Jp.mean(axis=0)
    C = np.einsum("kia,ab,kjb->kij", Jd, unc.cov, Jd)
    C = C + (1.0 - 1.0 / K) * (unc.position_noise + model_error ** 2 * np.eye(3))[None]
    return e, 0.5 * (C + C.transpose(0, 2, 1))


CORRELATED = "+ model error (correlated, REML)"
"""Prediction label of the joint-space Gaussian process model error (:mod:`.campaign_gp`)."""


def _stated(block) -> float:
    """The block's stated sigma (length unit): 1 / its rows' median weight."""
    w = np.asarray(block.weights, dtype=float)
    return float(1.0 / np.median(w[w > 0]))


def _seen(block):
    return block.Q[np.all(block.weights > 0, axis=1)]


def placements(campaign) -> list[list]:
    """The campaign's pivot blocks grouped by placement: blocks whose points a distance block
    links are one group (one placement of a socket tool), ``[[Block, ...], ...]`` in file order."""
    pivots = [b for b in campaign.blocks if b.type.name == "pivot"]
    group = {b.entities[0]: i for i, b in enumerate(pivots)}
    for d in (b for b in campaign.blocks if b.type.name == "distance"):
        ids = [group[k] for k in d.entities if k in group]
        for k, g in list(group.items()):
            if g in ids:
                group[k] = min(ids)
    out = {}
    for b in pivots:
        out.setdefault(group[b.entities[0]], []).append(b)
    return list(out.values())


ERROR_MODELS = {"placements": "uniform", "placements, distance": "distance"}
"""Prediction label -> form of the model error scaled by leave one placement out (module docstring)."""


def _row_error_forms(Q, Q_train, form: str) -> np.ndarray:
    """Covariance forms ``S_i`` ``(K, 3, 3)`` of an error independent from row to row:
    ``'uniform'`` ``I``; ``'distance'`` ``d_i^2 I`` with ``d_i`` the joint-space distance (radians)
    of ``q_i`` from the nearest training row ``Q_train`` (an error whose standard deviation grows
    linearly away from the calibration configurations)."""
    if form == "uniform":
        return np.tile(np.eye(3), (len(Q), 1, 1))
    d2 = np.min(sq_distances(Q, Q_train), axis=1)
    return d2[:, None, None] * np.eye(3)[None]


def deviation_error_forms(Q, Q_train, form: str) -> np.ndarray:
    """``M_i`` ``(K, 3, 3)``: the covariance of ``e_i = p_i - p_bar`` that a row-independent error
    of covariance ``S_i`` (:func:`_row_error_forms`) adds, ``(1 - 2/K) S_i + sum_j S_j / K^2``
    (``(1 - 1/K) I`` for the uniform error)."""
    S = _row_error_forms(np.asarray(Q, dtype=float), np.asarray(Q_train, dtype=float), form)
    K = len(S)
    return (1.0 - 2.0 / K) * S + S.sum(axis=0)[None] / K ** 2


def _training_rows(campaign) -> np.ndarray:
    return np.concatenate([_seen(b) for b in campaign.blocks if b.type.name == "pivot"])


def held_out_socket_errors(layout, campaign, iterations: int = 300, prior=None, forms=("uniform",)) -> tuple:
    """Deviations of the rows of every left-out fold, predicted by a refit without it: one
    placement per fold (:func:`placements`) when the campaign has several, else one socket; the
    fold's blocks and the distances naming their points are left out. Returns ``(E (n, 3), C (n, 3,
    3), {form: M (n, 3, 3)})``: the deviations, their predicted covariances without model error and
    the model error's form per row for each of ``forms`` (:func:`deviation_error_forms`, against
    the fold's training rows), for :func:`optcal.problem.model_error.estimate_model_error`; empty
    with a single socket, or when no fold converges to a finite covariance."""
    groups = placements(campaign)
    folds = groups if len(groups) > 1 else [[b] for g in groups for b in g]
    errs, covs, shapes = [], [], {f: [] for f in forms}
    for fold in folds if len(folds) > 1 else []:
        points = {b.entities[0] for b in fold}
        blocks = [b for b in campaign.blocks if not points.intersection(b.entities)]
        keys = {k for b in blocks for k in b.entities}
        sub = Campaign(campaign.path, blocks, {k: v for k, v in campaign.entities.items() if k in keys},
                       campaign.kind)
        res = fit_campaign(campaign_problem(layout, sub, prior), options={"max_iter": iterations})
        if res.uncertainty is None:
            continue
        Q_train = _training_rows(sub)
        for out in fold:
            Q = _seen(out)
            e, C = deviation_and_covariance(res, Q)
            errs.append(e)
            covs.append(C)
            for f in forms:
                shapes[f].append(deviation_error_forms(Q, Q_train, f))
    if not errs:
        return np.zeros((0, 3)), np.zeros((0, 3, 3)), {f: np.zeros((0, 3, 3)) for f in forms}
    return np.concatenate(errs), np.concatenate(covs), {f: np.concatenate(v) for f, v in shapes.items()}


def campaign_coverage(layout, train, tests, iterations: int = 300, prior=None) -> list[dict]:
    """Coverage rows of a calibration on campaign file ``train`` judged on the campaign files
    ``tests``: one row without the model-error term, one with it from the training rows'
    leave-one-out errors, one from the training placements (or sockets) left out, uniform, one
    of the distance form scaled by the same folds, and one of the correlated model error
    (module docstring).

    Returns
    -------
    list of dict
        ``{"train", "status", "prediction", "n", "coverage", "nees", "mean_deviation",
        "consistency", "rms", "predicted_rms", "sigma", "model_error", "error_form"}`` (length unit,
        ``error_form`` ``'correlated'`` adds ``length_scale`` (radians) and ``noise_factor``;
        ``model_error`` per radian for ``error_form`` ``'distance'``;
        ``mean_deviation`` and ``rms`` of ``|e|``, ``consistency`` MUKCa's pivot consistency of the
        held-out rows by :func:`optcal.measures.consistency.pivot_consistency` (the same figure, a
        cross-check), ``predicted_rms`` of ``sqrt(tr C)``).
    """
    robot = layout.robot
    campaign = load_campaign(train, robot)
    problem = campaign_problem(layout, campaign, prior)
    res = fit_campaign(problem, options={"max_iter": iterations})
    if res.uncertainty is None:
        raise RuntimeError(f"{train}: the calibration diverged")
    tau = estimate_model_error(*pivot_loo_errors(problem, res.x, res.uncertainty))
    E, C0, forms = held_out_socket_errors(layout, campaign, iterations, prior,
                                          tuple(ERROR_MODELS.values()))
    scales = {label: estimate_model_error(E, C0, shapes=forms[form]) for label, form in ERROR_MODELS.items()}
    camps = [load_campaign(path, robot) for path in tests]
    blocks = [b for camp in camps for b in camp.blocks if b.type.name == "pivot"]
    seen = [pivot_consistency(layout, problem.to_full(res.x), camp) for camp in camps]
    n_rows = [sum(len(_seen(b)) for b in c.blocks if b.type.name == "pivot") for c in camps]
    consistency = float(np.dot([s["mean"] for s in seen], n_rows) / max(sum(n_rows), 1))
    limit = scipy.stats.chi2.ppf(LEVEL, 3)
    Q_train = _training_rows(campaign)
    seen_rows = [_seen(b) for b in blocks]
    base = [deviation_and_covariance(res, Q) for Q in seen_rows]  # the same for every prediction below
    e = np.concatenate([p[0] for p in base])
    gp = CorrelatedModelError(problem, res)
    pred = res.predictor[0]
    correlated = np.concatenate([gp.deviation_covariance(pred.positions_and_jacobian(Q)[1], Q, _stated(b))
                                 for b, Q in zip(blocks, seen_rows)])
    rows = []
    for label, form, me in (("parameters + noise", "uniform", 0.0), ("+ model error (rows)", "uniform", tau),
                            *((f"+ model error ({k})", f, scales[k]) for k, f in ERROR_MODELS.items()),
                            (CORRELATED, "correlated", gp.tau)):
        C = correlated if form == "correlated" else np.concatenate(
            [C + me ** 2 * deviation_error_forms(Q, Q_train, form) for (_, C), Q in zip(base, seen_rows)])
        q = nees(e, C)
        rows.append({"train": Path(train).name, "status": res.status.value, "prediction": label, "n": int(len(e)),
                     "coverage": float(np.mean(q <= limit)), "nees": float(np.mean(q) / 3.0),
                     "mean_deviation": float(np.mean(np.linalg.norm(e, axis=1))), "consistency": consistency,
                     "rms": float(np.sqrt(np.mean(np.sum(e ** 2, axis=1)))),
                     "predicted_rms": float(np.sqrt(np.mean(np.trace(C, axis1=1, axis2=2)))),
                     "sigma": float(np.sqrt(res.uncertainty.position_noise[0, 0])), "model_error": float(me),
                     **({"length_scale": gp.hyper["ell"] if math.isfinite(gp.hyper["ell"]) else None, "noise_factor": math.sqrt(gp.hyper["phi2"])}
                        if form == "correlated" else {}),
                     "error_form": form})
    return rows


def study_coverage(spec, labels=None) -> list[dict]:
    """:func:`campaign_coverage` of every fit of a campaign study ``spec``
    (:class:`~optcal.study.campaign_file.CampaignStudySpec`), or of the fits named in ``labels``;
    each row gains ``"data"`` (the study's name) and ``"fit"`` (the fit's label)."""
    robot = load_robot(spec.robot_path, spec.chain)
    layout = study_layout(spec, robot)
    rows = []
    for i, fit in enumerate(spec.fits):
        if labels is None or fit["label"] in labels:
            own = fit_layout(spec, robot, layout, fit, i)
            rows += [{"data": spec.name, "fit": fit["label"], **r}
                     for r in campaign_coverage(own, fit["train"], fit["test"], spec.iterations, fit.get("prior"))]
    return rows
