"""The cross-validated choice of the Tikhonov weight (``--lambda cv``) and the warning of a choice at
an end of its grid (:mod:`optcal.problem.lambda_choice` re-exports both).

:func:`cross_validated_lambda` scores the weights of :data:`CV_GRID` by k-fold cross-validation and
chooses with :func:`one_se_choice` (paired one-standard-error rule, frames only unless beaten at
5 %). A choice at the grid's bottom extends it downwards, at most :data:`EXTEND_DECADES` decades;
a choice still at an end (of this grid, or of the GCV / L-curve / evidence paths) is reported by
:func:`edge_warning`.
"""
from __future__ import annotations

import numpy as np

from .crossval import cross_validate, kfold_splits, paired_difference

EXTEND_DECADES = 4
"""Most decades a choice at an end of its grid extends it by (:func:`cross_validated_lambda`,
:func:`optcal.problem.lambda_choice.choose_lambda_linear`); bounded, so that a criterion that keeps
falling towards ``lam -> 0`` (noise-free data) or ``lam -> infinity`` stops there, and the choice
warns (:func:`edge_warning`)."""


CV_GRID = tuple(10.0 ** k for k in range(-4, 7)) + (1e10,)
"""Tikhonov weights tried by :func:`cross_validated_lambda`. ``lam`` is the ratio of the noise
variance of a (whitened, length-unit) row to the prior variance of a scaled error (MAP reading),
so ``1e-4 .. 1e6`` spans a prior 100 times looser than the noise to 1000 times tighter; the last,
``1e10`` (a prior 10^5 times tighter than the noise), is the frames-only fit (the frames are not
regularized): the limit ``lam -> infinity`` is on the grid, so "no joint errors" is a candidate."""
CV_FOLDS = 5
ONE_SE = 1.0
"""The one-standard-error rule's width: the standard rule (Breiman et al. 1984; Hastie, Tibshirani &
Friedman, "The Elements of Statistical Learning", 2nd ed., section 7.10), not a tuned value."""
FRAMES_Z = 1.645
"""One-sided z of the single paired test of the chosen weight against the frames-only end of the
grid: the conventional 5 % level (one test, the chosen weight only: no multiplicity correction)."""
CV_RULE = ("the largest lambda within one paired standard error of the cross-validation minimum, kept "
           "only if it beats the frames-only fit at the one-sided 5 % level")
"""The rule of :func:`cross_validated_lambda`, as reported (JSON ``lambda_cv.rule``)."""


def one_se_choice(errors, z: float = FRAMES_Z) -> tuple[int, list, list]:
    """``(k, vs_best, vs_last)``: the weight chosen among held-out errors ``errors`` ``(K, n)`` of
    ``K`` increasing weights scored on the same ``n`` measurements, the last the frames-only fit.

    1. ``b`` is the cross-validation minimum (smallest mean squared held-out error); ``k`` the
       largest ``k >= b`` whose paired mean ``d_k = mean_i(e_k,i^2 - e_b,i^2)`` is at most
       :data:`ONE_SE` standard errors of that mean (``d_b = 0``: ``b`` itself qualifies).
    2. Unless ``k`` is the last weight, it is kept only when it beats the last (frames only) in a
       one-sided paired test, ``mean_i(e_k,i^2 - e_last,i^2) + z se < 0``; else ``k`` = the last.

    ``vs_best`` and ``vs_last`` hold ``(paired mean, its standard error)`` per weight against ``b``
    and against the last (squared length).
    """
    errors = np.asarray(errors, dtype=float)
    best, last = int(np.argmin(np.mean(errors ** 2, axis=1))), len(errors) - 1

    def against(ref):
        return [(d["mean_sq_diff"], d["se"]) for d in (paired_difference(e, errors[ref]) for e in errors)]

    vs_best, vs_last = against(best), against(last)
    k = max(j for j in range(best, len(errors)) if vs_best[j][0] <= ONE_SE * vs_best[j][1])
    if not vs_last[k][0] + z * vs_last[k][1] < 0.0:
        k = last  # also k == last: its difference to itself is 0
    return k, vs_best, vs_last


def cross_validated_lambda(fit, predict, measurements, grid=CV_GRID, folds: int = CV_FOLDS, seed=0,
                           extend: int = EXTEND_DECADES):
    """``(lam, scores)``: the Tikhonov weight chosen by k-fold cross-validation on the data with the
    paired one-standard-error rule, frames only unless the data reject it (issue 22 item 9).

    Every ``lam`` of ``grid`` is fitted on the same ``folds``-fold splits of ``measurements``, and
    every measurement gets its held-out position error ``e_lam,i``. The top of the grid is in effect
    the frames-only fit (joint errors held at the prior's mean), so "no joint errors" competes like
    any other weight. :func:`one_se_choice`: the **largest** ``lam`` (the strongest prior) whose
    held-out mean squared error is within one standard error of the cross-validation minimum
    (models a standard error apart are not told apart by the data: take the simplest, the 1-SE
    rule of Breiman et al. 1984 and Hastie et al. section 7.10), kept only when it beats the
    frames-only fit in one paired one-sided test at 5 % (frames only is the null hypothesis "the
    joint errors are zero"; the calibration adds joint errors only when the held-out poses reject
    it). Both standard errors are **paired**: every ``lam`` is scored on the same poses, so the
    pose-to-pose scatter common to all weights (the ~10 % standard error of one RMS of 23-34
    poses) cancels. docs/solvers.md gives the leave-one-out figures of the rules tried.

    A choice at the grid's smallest weight extends the grid downwards, one step of the grid's
    first ratio (a decade) at a time, at most ``extend`` steps, until the choice is inside it; the
    top needs no extension (it is ``lam -> infinity``, frames only). A choice still at
    ``scores[0]`` is at the lower end (:func:`edge_warning`).

    Parameters
    ----------
    fit : callable ``(train MeasurementSet, lam) -> model``
    predict : callable ``(model, Q (K, N)) -> T (K, 4, 4)``
    measurements : MeasurementSet
    grid : sequence of float
        Increasing, at least two values.
    folds : int
        Capped at the number of measurements.
    seed : int
    extend : int
        Most weights added below the grid (default :data:`EXTEND_DECADES`).

    Returns
    -------
    lam : float
    scores : list of dict
        ``{"lambda", "rms", "rms_se", "vs_best", "vs_best_se", "vs_frames", "vs_frames_se"}`` per
        weight tried, increasing (robot length unit; ``vs_best`` / ``vs_frames`` the paired mean of
        ``e^2 - e_min^2`` / ``e^2 - e_frames^2`` and its standard error, squared length).
    """
    splits = kfold_splits(measurements.n_poses, min(int(folds), measurements.n_poses), seed)
    errors, scores = [], []

    def score(lam):
        held = cross_validate(lambda train: fit(train, lam), predict, measurements, splits)
        s = held.summary()["position"]
        return held.position, {"lambda": float(lam), "rms": s["rms"], "rms_se": s["rms_se"]}

    for lam in grid:
        e, s = score(lam)
        errors.append(e)
        scores.append(s)
    k, vs_best, vs_last = one_se_choice(errors)
    ratio = float(grid[1]) / float(grid[0])
    for _ in range(int(extend)):
        if k != 0:
            break
        e, s = score(float(f"{scores[0]['lambda'] / ratio:.12g}"))  # 1e-05, not 1.0000000000000002e-05
        errors.insert(0, e)
        scores.insert(0, s)
        k, vs_best, vs_last = one_se_choice(errors)
    for score_k, (d, se), (f, fse) in zip(scores, vs_best, vs_last):
        score_k.update(vs_best=d, vs_best_se=se, vs_frames=f, vs_frames_se=fse)
    return scores[k]["lambda"], scores


def edge_warning(method: str, lam: float, edge: str | None) -> str | None:
    """The warning of a ``--lambda method`` choice ``lam`` at the ``edge`` (``'lower'`` /
    ``'upper'``) of its grid, already extended (:data:`EXTEND_DECADES`), or None inside it."""
    if edge is None:
        return None
    if edge == "lower":
        return (f"--lambda {method}: lambda at the grid's lower end: the data ask for less regularization than "
                f"the grid offers (lambda {lam:.3g}): the fit is nearly unregularized; give --lambda N to go lower")
    return (f"--lambda {method}: lambda at the grid's upper end: the data ask for more regularization than the "
            f"grid offers (lambda {lam:.3g}): the regularized parameters stay near 0; give --lambda N to go higher")
