"""A lambda choice at an end of its grid: the grid is extended (bounded), and a choice still at an end
warns (``edge``, :func:`optcal.problem.lambda_choice.edge_warning`)."""
from __future__ import annotations

import numpy as np
import pytest

from optcal.data import MeasurementSet
from optcal.problem.lambda_choice import (CV_GRID, EXTEND_DECADES, choose_lambda_linear, cross_validated_lambda,
                                          edge_warning)

from .test_lambda_choice import _ridge_fit as _fit, _ridge_predict as _predict


def _case(seed, noise, m=30, k=6, scale=1e-3, error=300.0):
    """``p_i = c + q_i W + noise N(0, I)`` with small ``q`` (``scale``) and large ``W`` (``error``): the
    prior variance ``error^2`` far above the noise's, the MAP weight ``noise^2 / error^2`` far below
    the default grid's 1e-4."""
    rng = np.random.default_rng(seed)
    q = scale * rng.normal(size=(m, k))
    W = error * rng.normal(size=(k, 3))
    return MeasurementSet(q=q, positions=np.array([5.0, -2.0, 1.0]) + q @ W + noise * rng.normal(size=(m, 3)))


def test_cv_extends_its_grid_below_the_default_when_the_data_ask_for_less():
    """MAP weight 0.3^2 / 300^2 = 1e-6 (q^T q ~ 3e-5): on the default grid the choice is its bottom;
    extended by decades, the choice is inside the extended grid, within a decade of 1e-6, and
    predicts held-out poses better than the default grid's bottom."""
    lam, scores = cross_validated_lambda(_fit, _predict, _case(0, noise=0.3))
    grid = [s["lambda"] for s in scores]
    added = len(grid) - len(CV_GRID)
    assert grid[added:] == list(CV_GRID) and 1 <= added <= EXTEND_DECADES
    assert grid[:added] == pytest.approx([CV_GRID[0] * 10.0 ** (j - added) for j in range(added)])  # decades
    assert lam != grid[0] and 1e-7 <= lam <= 1e-5
    assert scores[grid.index(lam)]["rms"] < scores[added]["rms"]
    default_only = cross_validated_lambda(_fit, _predict, _case(0, noise=0.3), extend=0)[0]
    assert default_only == CV_GRID[0]


def test_cv_extension_is_bounded_and_a_choice_at_its_end_warns():
    """Noise-free data: the held-out error falls to lam -> 0; the grid grows by EXTEND_DECADES only and
    the choice is its bottom, which the warning names."""
    lam, scores = cross_validated_lambda(_fit, _predict, _case(1, noise=0.0))
    assert len(scores) == len(CV_GRID) + EXTEND_DECADES
    assert lam == scores[0]["lambda"] == pytest.approx(CV_GRID[0] * 10.0 ** -EXTEND_DECADES)
    text = edge_warning("cv", lam, "lower")
    assert "lambda at the grid's lower end: the data ask for less regularization than the grid offers" in text
    assert edge_warning("cv", lam, None) is None


def test_gcv_at_an_end_of_its_path_says_so():
    """Noise-free data: GCV falls to the bottom of its path (edge 'lower'); data unrelated to ``A``
    (pure noise): its top, extended EXTEND_DECADES decades above s_max^2 (edge 'upper'); noisy data
    of a well-posed problem: inside (edge None)."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(60, 8)) * np.logspace(0, -3, 8)
    y = rng.normal(size=8)
    exact = choose_lambda_linear(A, A @ y)
    assert exact.edge == "lower" and exact.lam == pytest.approx(exact.curve.lam[0], rel=1e-3)
    smax2 = np.linalg.svd(A, compute_uv=False)[0] ** 2
    for seed in range(5):
        noise = choose_lambda_linear(A, np.random.default_rng(seed).normal(size=60))
        if noise.edge == "upper":
            break
    assert noise.edge == "upper" and np.log10(noise.curve.lam[-1] / smax2) == pytest.approx(EXTEND_DECADES, abs=0.06)
    assert "grid's upper end: the data ask for more regularization" in edge_warning("gcv", noise.lam, noise.edge)
    inside = choose_lambda_linear(A, A @ y + 0.01 * rng.normal(size=60))
    assert inside.edge is None and inside.curve.lam[-1] == pytest.approx(smax2)
