"""The search of a pose design (:mod:`optcal.analysis.design`): information-matrix algebra
(rank-``r`` updates of ``M^-1`` and ``log det M``), the O1..O5 criteria with their
branch-and-bound upper bounds, the greedy start, and DETMAX / exchange over candidate blocks."""
from __future__ import annotations

import numpy as np

from ..checks import choice, integer
from ..errors import ProblemError, where
from .observability import check_index_name, index_from_eigenvalues, observability_indices

WHAT = "pose design"
START_RIDGE = 1e-6
"""Ridge of the greedy start, relative to the mean diagonal of a candidate's information."""
IMPROVEMENT_RTOL = 1e-10
"""An exchange is kept when the criterion grows by more than this (relative)."""
EIG_CHUNK = 2048
"""Candidates per batched eigenvalue evaluation (memory ``EIG_CHUNK * n^2`` floats)."""
BOUND_DIM = 2
"""Size ``p`` of the eigen-subspaces used for the branch-and-bound upper bounds (O2, O3, O4);
2 x 2 problems have closed-form eigenvalues."""
BOUND_CHUNK = 64
"""Candidates evaluated exactly per branch-and-bound round."""


# ---- information-matrix algebra ------------------------------------------------------------
def information(blocks: np.ndarray, idx=None) -> np.ndarray:
    """``M = sum_k A_k^T A_k`` over the blocks ``idx`` (default all); ``(K, r, n) -> (n, n)``."""
    B = blocks if idx is None else blocks[np.asarray(idx, dtype=int)]
    return np.einsum("kri,krj->ij", B, B)


def _projections(M_inv: np.ndarray, blocks: np.ndarray):
    """``W_k = A_k M^-1`` ``(K, r, n)`` and ``S_k = A_k M^-1 A_k^T`` ``(K, r, r)``."""
    # stacked (r x n) @ (n x n) products: small per-matrix BLAS calls, never a multithreaded GEMM
    # (OpenBLAS threads busy-waiting on a loaded machine made one big GEMM several times slower)
    W = blocks @ M_inv
    return W, W @ blocks.transpose(0, 2, 1)


def logdet_change(M_inv: np.ndarray, blocks: np.ndarray, sign: int = 1) -> np.ndarray:
    """``log det(M + sign A_k^T A_k) - log det(M)`` for every block (matrix determinant lemma).

    Parameters
    ----------
    M_inv : ndarray, shape ``(n, n)``
        Inverse information matrix.
    blocks : ndarray, shape ``(K, r, n)``
    sign : {+1, -1}
        Add (+1) or remove (-1) the block.

    Returns
    -------
    ndarray, shape ``(K,)``
        ``log det(I_r + sign S_k)``; ``-inf`` where that determinant is <= 0 (the change makes
        ``M`` singular). Cost ``O(K r n^2)``.
    """
    _, S = _projections(M_inv, blocks)
    return _logdet_pd(np.eye(blocks.shape[1])[None] + sign * S)


def _logdet_pd(C: np.ndarray) -> np.ndarray:
    """``log det C_k`` of symmetric ``(K, r, r)`` matrices; ``-inf`` where not positive definite."""
    L, ok = _cholesky(C)
    ld = 2.0 * np.sum(np.log(np.diagonal(L, axis1=1, axis2=2)), axis=1)
    return np.where(ok, ld, -np.inf)


def _cholesky(C: np.ndarray):
    """Cholesky factors of small symmetric matrices ``(K, r, r)``, vectorized over ``K`` (no
    per-matrix LAPACK call).

    Returns
    -------
    L : ndarray, shape ``(K, r, r)``
        Lower triangular, ``C_k = L_k L_k^T`` where ``ok[k]``; unit pivots elsewhere.
    ok : ndarray of bool, shape ``(K,)``
        ``C_k`` is positive definite (every pivot > 0).
    """
    K, r, _ = C.shape
    L = np.zeros_like(C)
    ok = np.ones(K, dtype=bool)
    for j in range(r):
        d = C[:, j, j] - np.einsum("kp,kp->k", L[:, j, :j], L[:, j, :j])
        ok &= d > 0
        dj = np.sqrt(np.where(d > 0, d, 1.0))
        L[:, j, j] = dj
        for i in range(j + 1, r):
            L[:, i, j] = (C[:, i, j] - np.einsum("kp,kp->k", L[:, i, :j], L[:, j, :j])) / dj
    return L, ok


def _forward_solve(L: np.ndarray, W: np.ndarray) -> np.ndarray:
    """``L_k^-1 W_k`` for lower-triangular ``L`` ``(K, r, r)`` and ``W`` ``(K, r, n)``."""
    Y = np.empty_like(W)
    for j in range(L.shape[1]):
        Y[:, j] = (W[:, j] - np.einsum("kp,kpn->kn", L[:, j, :j], Y[:, :j])) / L[:, j, j, None]
    return Y


class _State:
    """Information matrix ``M`` and its inverse for one design, updated block by block."""

    def __init__(self, M: np.ndarray, M_inv: np.ndarray):
        self.M, self.M_inv = M, M_inv

    @classmethod
    def exact(cls, blocks: np.ndarray, idx) -> "_State | None":
        """From scratch (Cholesky); None when ``M`` is not positive definite."""
        M = information(blocks, idx)
        try:
            L = np.linalg.cholesky(M)
        except np.linalg.LinAlgError:
            return None
        L_inv = np.linalg.solve(L, np.eye(len(M)))
        return cls(M, L_inv.T @ L_inv)

    def copy(self) -> "_State":
        return _State(self.M.copy(), self.M_inv.copy())

    def update(self, A: np.ndarray, sign: int) -> None:
        """``M <- M + sign A^T A`` with the Woodbury identity for the inverse; ``A`` ``(r, n)``."""
        W = A @ self.M_inv
        C = sign * np.eye(A.shape[0]) + W @ A.T
        self.M_inv = self.M_inv - W.T @ np.linalg.solve(C, W)
        self.M = self.M + sign * (A.T @ A)


# ---- criteria ------------------------------------------------------------------------------
class _Criterion:
    """A design criterion (larger is better): its value and its value after each change.

    The base class is the eigenvalue route (O2, O3, O4): the exact value after a change comes
    from the eigenvalues of ``M +- A^T A`` (batched); :meth:`best_add` scans every candidate.
    """

    def __init__(self, name: str, m: int):
        self.name, self.m = name, m

    def value(self, st: _State) -> float:
        return float(index_from_eigenvalues(self.name, np.linalg.eigvalsh(st.M), self.m))

    def after(self, st: _State, blocks: np.ndarray, sign: int) -> np.ndarray:
        """Criterion after adding (``sign=1``) / removing (-1) each block, shape ``(K,)``."""
        out = np.empty(len(blocks))
        for a in range(0, len(blocks), EIG_CHUNK):
            B = blocks[a:a + EIG_CHUNK]
            Mk = st.M[None] + sign * np.einsum("kri,krj->kij", B, B)
            out[a:a + EIG_CHUNK] = index_from_eigenvalues(self.name, np.linalg.eigvalsh(Mk), self.m)
        return out

    def best_add(self, st: _State, blocks: np.ndarray, taken: np.ndarray) -> tuple[int, float]:
        """The candidate not ``taken`` whose addition gives the largest criterion, and that value."""
        v = self.after(st, blocks, +1)
        v[taken] = -np.inf
        c = int(np.argmax(v))
        return c, float(v[c])


class _BoundedCriterion(_Criterion):
    """O2, O3, O4: the best addition by an exact branch and bound (:meth:`best_add`)."""

    def best_add(self, st: _State, blocks: np.ndarray, taken: np.ndarray) -> tuple[int, float]:
        """Same answer as the full scan of :class:`_Criterion`, evaluating few candidates exactly.

        With ``V_lo`` (``V_hi``) the eigenvectors of the ``p`` smallest (largest) eigenvalues of
        ``M`` (``p = BOUND_DIM``), Cauchy interlacing gives
        ``lambda_min(M + A^T A) <= lambda_min(V_lo^T (M + A^T A) V_lo)`` and
        ``lambda_max(M + A^T A) >= lambda_max(V_hi^T (M + A^T A) V_hi)``, ``p x p`` problems.
        O2, O3, O4 grow with ``lambda_min`` and fall with ``lambda_max``, so these give an upper
        bound per candidate; candidates are evaluated exactly in decreasing bound order until
        the best exact value exceeds every remaining bound.
        """
        lam, V = np.linalg.eigh(st.M)
        if len(lam) < BOUND_DIM:
            return super().best_add(st, blocks, taken)
        lo = _compressed_eig(blocks, lam[:BOUND_DIM], V[:, :BOUND_DIM])[:, 0]
        hi = _compressed_eig(blocks, lam[-BOUND_DIM:], V[:, -BOUND_DIM:])[:, -1]
        ub = index_from_eigenvalues(self.name, np.stack([lo, hi], axis=1), self.m)
        ub[taken] = -np.inf
        order = np.argsort(-ub, kind="stable")
        best, best_c = -np.inf, -1
        for a in range(0, len(order), BOUND_CHUNK):
            chunk = order[a:a + BOUND_CHUNK]
            if not np.isfinite(ub[chunk[0]]) or ub[chunk[0]] * (1.0 + 1e-9) <= best:
                break
            vals = self.after(st, blocks[chunk], +1)
            j = int(np.argmax(vals))
            if vals[j] > best:
                best, best_c = float(vals[j]), int(chunk[j])
        return best_c, best


def _compressed_eig(blocks: np.ndarray, lam: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Eigenvalues of the 2 x 2 ``diag(lam) + (A V)^T (A V)`` per block, ascending, ``(K, 2)``.

    Closed form (``mean -+ sqrt(half_diff^2 + offdiag^2)``): no per-matrix LAPACK call.
    """
    G = blocks @ V  # (K, r, 2)
    a = lam[0] + np.einsum("kr,kr->k", G[:, :, 0], G[:, :, 0])
    d = lam[1] + np.einsum("kr,kr->k", G[:, :, 1], G[:, :, 1])
    b = np.einsum("kr,kr->k", G[:, :, 0], G[:, :, 1])
    mean, rad = 0.5 * (a + d), np.hypot(0.5 * (a - d), b)
    return np.stack([mean - rad, mean + rad], axis=1)


class _DCriterion(_Criterion):
    """O1 / D-optimality through ``log det M`` (O1 is monotone in it for a fixed count)."""

    def value(self, st: _State) -> float:
        s, ld = np.linalg.slogdet(st.M)
        return float(ld) if s > 0 else -np.inf

    def after(self, st, blocks, sign):
        return self.value(st) + logdet_change(st.M_inv, blocks, sign)


class _ACriterion(_Criterion):
    """O5 / A-optimality, ``1 / tr(M^-1)``, with the trace update of the module docstring."""

    def value(self, st: _State) -> float:
        lam = np.linalg.eigvalsh(st.M)
        return float(1.0 / np.sum(1.0 / lam)) if lam[0] > 0 else 0.0

    def after(self, st, blocks, sign):
        # tr((M + c A^T A)^-1) = tr(M^-1) - c tr(D^-1 W W^T) = tr(M^-1) - c ||L^-1 W||_F^2 with
        # D = I + c S = L L^T (positive definite exactly when M + c A^T A is), W = A M^-1
        W, S = _projections(st.M_inv, blocks)
        L, ok = _cholesky(np.eye(blocks.shape[1])[None] + sign * S)
        Y = _forward_solve(L, W)
        tr = np.trace(st.M_inv) - sign * np.einsum("krn,krn->k", Y, Y)
        return np.where(ok & (tr > 0), 1.0 / np.where(tr > 0, tr, 1.0), 0.0)


def _criterion(name: str, m: int) -> _Criterion:
    return {"O1": _DCriterion, "O5": _ACriterion}.get(name, _BoundedCriterion)(name, m)


def _improves(new: float, old: float) -> bool:
    return bool(np.isfinite(new)) and new > old + IMPROVEMENT_RTOL * max(abs(old), 1e-300)


# ---- algorithms ----------------------------------------------------------------------------
def greedy_start(blocks: np.ndarray, count: int) -> np.ndarray:
    """Sequential D-optimal design: ``count`` indices added one at a time from ``delta I``.

    Parameters
    ----------
    blocks : ndarray, shape ``(K, r, n)``
    count : int

    Returns
    -------
    ndarray of int, shape ``(count,)``, in the order added.
    """
    n = blocks.shape[2]
    delta = START_RIDGE * float(np.einsum("kri,kri->", blocks, blocks)) / (len(blocks) * n)
    st = _State(delta * np.eye(n), np.eye(n) / delta)
    taken = np.zeros(len(blocks), dtype=bool)
    order = []
    for _ in range(count):
        gain = logdet_change(st.M_inv, blocks, +1)
        gain[taken] = -np.inf
        c = int(np.argmax(gain))
        order.append(c)
        taken[c] = True
        st.update(blocks[c], +1)
    return np.array(order, dtype=int)


def _excursion(blocks, design: list, st: _State, crit: _Criterion, k: int):
    """Add the ``k`` best candidates, then remove ``k`` design points; returns the new design."""
    design = list(design)
    st = st.copy()
    taken = np.zeros(len(blocks), dtype=bool)
    taken[design] = True
    for _ in range(k):
        c, v = crit.best_add(st, blocks, taken)
        if c < 0 or not np.isfinite(v):
            return None
        design.append(c)
        taken[c] = True
        st.update(blocks[c], +1)
    for _ in range(k):
        v = crit.after(st, blocks[design], -1)
        j = int(np.argmax(v))
        if not np.isfinite(v[j]):
            return None
        st.update(blocks[design[j]], -1)
        design.pop(j)
    return design


def exchange(blocks: np.ndarray, start, index: str = "O1", *, max_excursion: int = 3,
             max_exchanges: int = 1000):
    """DETMAX (O1) or index exchange (O2..O5) from a start design (see the module docstring).

    Parameters
    ----------
    blocks : ndarray, shape ``(K, r, n)``
        Scaled Jacobian blocks of the candidates.
    start : sequence of int
        Start design (indices into ``blocks``); ``M`` must be positive definite.
    index : {'O1', 'O2', 'O3', 'O4', 'O5'}
    max_excursion : int
        Longest excursion tried before stopping.
    max_exchanges : int
        Cap on accepted exchanges.

    Returns
    -------
    design : ndarray of int, shape ``(count,)``
        Sorted indices into ``blocks``.
    trajectory : ndarray, shape ``(n_exchanges + 1,)``
        The index after the start and after each accepted exchange (non-decreasing).
    """
    check_index_name(index, allow_condition=False)
    design = [int(c) for c in start]
    m = len(design) * blocks.shape[1]
    crit = _criterion(index, m)
    st = _State.exact(blocks, design)
    if st is None:
        raise ValueError("the start design is singular")
    exact = _Criterion(index, m)  # the index itself, by eigenvalues (crit may be a monotone surrogate)
    score = crit.value(st)
    trajectory = [exact.value(st)]
    while len(trajectory) <= max_exchanges:
        for k in range(1, max_excursion + 1):
            trial = _excursion(blocks, design, st, crit, k)
            new = _State.exact(blocks, trial) if trial is not None else None
            value = crit.value(new) if new is not None else -np.inf
            if _improves(value, score):
                design, st, score = trial, new, value
                trajectory.append(exact.value(st))
                break
        else:
            break
    return np.array(sorted(design), dtype=int), np.array(trajectory)


def select_from_blocks(blocks: np.ndarray, count: int, index: str = "O1", *, method: str = "auto",
                       start: str = "greedy", seed=0, max_excursion: int = 3):
    """Choose ``count`` of the candidate blocks (the linear-algebra core of :func:`design_poses`).

    Parameters
    ----------
    blocks : ndarray, shape ``(K, r, n)``
    count : int
    index : {'O1', ..., 'O5'}
    method : {'auto', 'greedy', 'random'}
        ``auto``: DETMAX for O1, exchange for O2..O5; ``greedy``: the sequential D-optimal
        start only; ``random``: a random subset.
    start : {'greedy', 'random'}
        Start design of the exchange (a singular random start falls back to greedy).
    seed : int or numpy.random.Generator

    Returns
    -------
    design : ndarray of int, shape ``(count,)``
        Sorted candidate indices.
    trajectory : ndarray
        Index values over the accepted exchanges (one value for 'greedy' / 'random').
    method : str
        The method that ran (``'detmax'``, ``'exchange'``, ``'greedy'`` or ``'random'``).
    """
    check_index_name(index, allow_condition=False)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    K, r, n = blocks.shape
    count = integer(count, where(WHAT, field="count"), ProblemError, lo=1, hi=K)  # at most the candidates
    if method == "random":
        design = np.sort(rng.choice(K, size=count, replace=False))
        return design, np.array([_set_index(blocks, design, index)]), "random"
    choice(method, where(WHAT, field="method"), ProblemError, ("auto", "greedy", "random"))
    choice(start, where(WHAT, field="start"), ProblemError, ("greedy", "random"))
    design = None
    if start == "random" and method == "auto":
        design = rng.choice(K, size=count, replace=False)
        if _State.exact(blocks, design) is None:
            design = None
    if design is None:
        design = greedy_start(blocks, count)
    if _State.exact(blocks, design) is None:
        raise ProblemError(f"{WHAT}: the {K} candidate poses do not determine the {n} identifiable "
                           f"parameters (singular information matrix); use more or more varied candidates")
    if method == "greedy":
        design = np.sort(design)
        return design, np.array([_set_index(blocks, design, index)]), "greedy"
    design, trajectory = exchange(blocks, design, index, max_excursion=max_excursion)
    return design, trajectory, "detmax" if index == "O1" else "exchange"


def _set_index(blocks, design, index) -> float:
    B = blocks[design]
    return observability_indices(B.reshape(-1, B.shape[2])).value(index)
