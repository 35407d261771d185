"""The linear algebra of an estimator's covariance on what the data determine
(:mod:`optcal.problem.uncertainty`, :mod:`optcal.measures.uncertainty`): the feasible directions
(constraints' null space, variables not at an active bound), the determined directions of a
stacked factor, and the sandwich ``H^-1 M H^-1`` on them."""
from __future__ import annotations

import numpy as np

from .. import linalg

BOUND_RTOL = 1e-6
"""A variable within ``BOUND_RTOL * max(|bound|, 1)`` of a finite bound is at it (active)."""


def feasible_basis(problem, x, c) -> tuple:
    """``(B, fixed names)``: orthonormal feasible directions ``(n_x, m)`` in column-scaled
    coordinates (null space of the constraints; the variables not at an active bound)."""
    n = problem.n_x
    if problem.has_constraints:
        return linalg.null_space(problem.constraint_matrix * c[None, :]), ()
    if problem.kind == "bounded" and problem.has_bounds:
        lo, hi = np.asarray(problem.lower, dtype=float), np.asarray(problem.upper, dtype=float)
        x = np.asarray(x, dtype=float)
        active = _at(x, lo) | _at(x, hi)  # an infinite bound (an unbounded variable) is never active
        names = problem.variable_layout.names
        return np.eye(n)[:, ~active], tuple(names[i] for i in np.flatnonzero(active))
    return np.eye(n), ()


def _at(x, bound) -> np.ndarray:
    """``x`` within ``BOUND_RTOL * max(|bound|, 1)`` of a finite ``bound`` (elementwise bool)."""
    finite = np.isfinite(bound)
    b = np.where(finite, bound, 0.0)
    return finite & (np.abs(x - b) <= BOUND_RTOL * np.maximum(1.0, np.abs(b)))


def describe_direction(v, names, factors, top: int = 4) -> str:
    """``'+0.71 d2 -0.71 d3'``: the largest components of direction ``v`` ``(n,)`` (file units,
    normalized), ``top`` at most."""
    w = np.asarray(v, dtype=float) * factors
    w = w / (np.linalg.norm(w) or 1.0)
    idx = [i for i in np.argsort(-np.abs(w))[:top] if abs(w[i]) >= 0.05]
    if w[idx[0]] < 0:
        w = -w
    return " ".join(f"{w[i]:+.2f} {names[i]}" for i in idx)


def determined_directions(stack, B, rtol: float, rank_cap=None) -> tuple:
    """The directions a stacked, column-scaled factor determines.

    Parameters
    ----------
    stack : ndarray, shape ``(k, m)``
        ``K B``: the estimator's stacked factor on the feasible directions.
    B : ndarray, shape ``(n_x, m)``
        Orthonormal feasible directions (column-scaled coordinates).
    rtol : float
        Singular values above ``rtol * s_max`` count.
    rank_cap : int, optional
        At most this many directions (the redundancy analysis' rank).

    Returns
    -------
    T : ndarray, shape ``(n_x, r)``
        Determined directions (orthonormal).
    inv : ndarray, shape ``(r,)``
        ``diag((T^T K^T K T)^-1) = s^-2``.
    s : ndarray
        Singular values of ``stack`` (all).
    rest : ndarray, shape ``(n_x, m - r)``
        The feasible directions not determined.
    """
    if B.shape[1]:
        _, s, Vt = np.linalg.svd(stack, full_matrices=True)
    else:
        s, Vt = np.zeros(0), np.zeros((0, 0))
    k = int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0
    if rank_cap is not None:
        k = min(k, int(rank_cap))
    return B @ Vt[:k].T, 1.0 / s[:k] ** 2, s, B @ Vt[k:].T


def sandwich(T, inv, parts, c) -> tuple:
    """``(Cov(z) (r, r), Cov(x) (n_x, n_x))`` of the estimator on ``T`` ``(n_x, r)``: ``H^-1 M H^-1``
    with ``M = sum_g (R_g T)^T (R_g T)`` over the noise groups' factors ``R_g`` (``Sigma_g = L_g
    L_g^T`` folded in), ``H^-1 = diag(inv)``, mapped back by the column scales ``c`` ``(n_x,)``."""
    M = sum(P.T @ P for P in (Rg @ T for Rg in parts)) if len(parts) else np.zeros((T.shape[1],) * 2)
    cov_z = inv[:, None] * M * inv[None, :]
    return cov_z, c[:, None] * (T @ cov_z @ T.T) * c[None, :]
