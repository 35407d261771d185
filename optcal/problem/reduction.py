"""Blockwise least-squares reduction of a calibration problem's data rows.

The whitened data residual ``r`` ``(M * rows,)`` and Jacobian ``J`` ``(M * rows, n_x)`` of
:class:`~optcal.problem.CalibrationProblem` are never formed at once: pose blocks
(:meth:`CalibrationProblem.data_blocks`) are folded into the QR factor of ``[J r]``
(:class:`optcal.blockqr.BlockQR`),

    ``[J r] = Q [[R, c], [0, rho]]``,   ``R`` ``(n_x, n_x)``, ``c = Q^T r`` ``(n_x,)``, ``rho >= 0``,

so time is linear in ``M`` and memory ``O(block)``. The *compressed* pair

    ``r_c = [c; rho]`` ``(n_x + 1,)``,   ``J_c = [R; 0]`` ``(n_x + 1, n_x)``

has ``||r_c|| = ||r||``, ``J_c^T J_c = J^T J``, ``J_c^T r_c = J^T r``, the same singular values
and the same least-squares (and damped least-squares) steps as ``(r, J)``: Gauss-Newton and
Levenberg-Marquardt iterate on it unchanged, and the result statistics (covariance, condition
number) are computed from it. The regularization rows ``sqrt(lam) S_x x`` are appended as usual.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..blockqr import BlockQR


@dataclass(frozen=True)
class Reduction:
    """QR reduction of the whitened data rows at one ``x``.

    Attributes
    ----------
    R : ndarray, shape ``(n_x, n_x)``
        Upper triangular, ``R^T R = J^T J``.
    qtr : ndarray, shape ``(n_x,)``
        ``Q^T r``.
    rho : float
        Norm of the part of ``r`` outside the range of ``J``, ``sqrt(||r||^2 - ||c||^2)`` with
        ``||r||^2`` summed directly (so ``||[c; rho]||^2`` is the directly summed ``||r||^2``).
    cost : float
        ``1/2 ||r||^2`` of the data rows.
    """

    R: np.ndarray
    qtr: np.ndarray
    rho: float
    cost: float


def reduce(problem, x, robust_weights=None) -> Reduction:
    """The :class:`Reduction` of ``problem``'s whitened data rows at ``x`` ``(n_x,)``."""
    n = problem.n_x
    acc = BlockQR(n + 1)
    ssq = 0.0
    for _, _, r, J in problem.data_blocks(x, robust_weights):
        acc.add(np.column_stack([J, r]))
        ssq += float(r @ r)
    Ra = acc.R
    c = Ra[:n, n]
    # ||r||^2 summed directly (as the uncompressed cost is), so that cost comparisons of nearby
    # iterates see the same round-off as before; rho is only ever used through ||r_c||.
    rho = float(np.sqrt(max(ssq - float(c @ c), 0.0)))
    return Reduction(R=Ra[:n, :n], qtr=c, rho=rho, cost=0.5 * ssq)


def compressed_data(problem, x, robust_weights=None):
    """``r_c`` ``(n_x + 1,)`` and ``J_c`` ``(n_x + 1, n_x)`` of the data rows (module docstring)."""
    red = reduce(problem, x, robust_weights)
    n = problem.n_x
    J_c = np.zeros((n + 1, n))
    J_c[:n] = red.R
    return np.append(red.qtr, red.rho), J_c


def compressed_residual_and_jacobian(problem, x, robust_weights=None):
    """The compressed pair with the regularization rows (``lam > 0``) appended,
    ``(n_x + 1 [+ n_x],)`` and ``(n_x + 1 [+ n_x], n_x)``."""
    r, J = compressed_data(problem, x, robust_weights)
    if problem.lam > 0:
        s = np.sqrt(problem.lam) * problem.regularization_scaling
        r = np.concatenate([r, s * np.asarray(x, dtype=float)])
        J = np.vstack([J, np.diag(s)])
    return r, J


def compressed_rows(problem) -> int:
    """Number of data rows of the compressed pair, ``n_x + 1``."""
    return problem.n_x + 1
