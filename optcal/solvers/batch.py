"""K problems of one structure at once: the stack a solver iterates on, its state and its outcome.

A back end's iteration is written once, over a *stack* of ``K`` problems:
:class:`ManyProblems` (a :class:`~optcal.problem.stacked.StackedProblem`, ``K`` trials of a
study, arrays ``(K, ...)``, per-problem values and masks ``(K,)``) or :class:`OneProblem` (one
:class:`~optcal.problem.CalibrationProblem`, ``K = 1``: the single solve, on the problem's own
arrays with scalar values and masks). A stack supplies the evaluations, the reductions (row
norms, dot products, finiteness) and the mask tests (``some``, ``every``, ``no``), each with the
arithmetic its problem has always used, so a single solve and a stacked one run the same steps,
stopping tests and statuses and each keeps its numbers bit for bit; the iteration combines
masks with ``&`` and ``|`` only (``~`` of a Python bool is not its negation: ``sp.no``). The run state is :class:`BatchRun` (``K`` problems) or :class:`OneRun` (a
:class:`~optcal.solvers.history.HistoryRecorder`).

A back end that declares :attr:`optcal.solvers.base.Solver.batch` solves a
:class:`optcal.problem.stacked.StackedProblem` (``K`` problems) in
:meth:`~optcal.solvers.base.Solver.solve_batch`: every step is a per-problem slice of a stacked
call (``matmul`` / ``pinv`` over ``(K, ...)`` stacks, row-wise reductions, or a per-problem call),
so a problem's numbers do not depend on which, or how many, other problems share its stack.
:class:`BatchRun` keeps the running problems' outcomes and best iterates (what
:class:`~optcal.solvers.history.HistoryRecorder` keeps for one), :class:`BatchFit` is the outcome
(:func:`optcal.solvers.base.finish_batch` adds what :func:`~optcal.solvers.result.make_result`
adds to a single solution).
"""
from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field

import numpy as np

from .result import Solution
from .space import all_finite, iteration_cost, norm, small_step


@dataclass
class BatchFit:
    """Per-problem outcome of a stacked solve (the parts of a :class:`Result` a study records).

    Attributes
    ----------
    x : ndarray, shape ``(K, n_x)``
    status, reason : list of Status, list of str
    iterations : ndarray of int, shape ``(K,)``
    r : ndarray, shape ``(K, M * rows)``
        Data residual at ``x`` (NaN where not known).
    history : dict
        Problem ``k`` -> ``[(x, cost), ...]`` for the problems whose history was asked for.
    best_x : ndarray, shape ``(K, n_x)``; best_cost : ndarray, shape ``(K,)``
    nonfinite : ndarray of bool, shape ``(K,)``
        The cost at ``x`` is not finite.
    """

    x: np.ndarray
    status: list
    reason: list
    iterations: np.ndarray
    r: np.ndarray
    history: dict = field(default_factory=dict)
    best_x: np.ndarray = None
    best_cost: np.ndarray = None
    nonfinite: np.ndarray = None


class BatchRun:
    """State of a stacked solve: outcomes, best iterates and histories of ``K`` problems.

    Parameters
    ----------
    K, n_x : int
    x0 : ndarray, shape ``(K, n_x)``
    cost0 : ndarray, shape ``(K,)``
    history : iterable of int
        Problems whose iterates are kept (:attr:`BatchFit.history`).
    """

    def __init__(self, K, n_x, x0, cost0, history):
        self.x = x0.copy()
        self.status = [None] * K
        self.reason = [None] * K
        self.iterations = np.zeros(K, dtype=int)
        self.best_x = np.full((K, n_x), np.nan)
        self.best_cost = np.full(K, np.inf)
        self.nonfinite = np.zeros(K, dtype=bool)  # stopped on a non-finite cost
        self.history = {int(k): [] for k in history}
        self._traced = np.zeros(K, dtype=bool)
        self._traced[list(self.history)] = True
        self.record(np.arange(K), x0, cost0)

    def record(self, idx, X, cost, steps=None):
        """:meth:`HistoryRecorder.record` for the problems ``idx`` (iterates ``X``, costs; step
        norms are not kept)."""
        ok = np.isfinite(X.sum(axis=1)) & np.isfinite(cost) & (cost < self.best_cost[idx])
        self.best_cost[idx[ok]] = cost[ok]
        self.best_x[idx[ok]] = X[ok]
        for j in np.flatnonzero(self._traced[idx]):
            self.history[int(idx[j])].append((X[j].copy(), float(cost[j])))

    def stop(self, idx, where, status, reason, it, X=None, evaluated=None):
        """End the problems ``idx[where]`` at iteration(s) ``it`` with iterate ``X[where]`` (default
        the current one; ``evaluated``: the residuals and Jacobians there, which :class:`OneRun`
        keeps for :attr:`Solution.evaluated`). Returns the mask of problems still running."""
        if not some(where):
            return ~where
        for j in np.flatnonzero(where):
            k = idx[j]
            self.status[k], self.reason[k] = status, reason
            self.iterations[k] = it
            if X is not None:
                self.x[k] = X[j]
        return ~where

    def best(self, idx):
        """The best recorded iterates of the problems ``idx`` ``(k, n_x)``."""
        return self.best_x[idx]

    def record_step(self, sp, idx, X, r, rr, step_z):
        """:meth:`record` of the iterates ``X`` of the problems ``idx`` of the stack ``sp``, reached
        by the steps ``step_z`` (``sp``'s scaled coordinates), with the residuals ``r`` there and
        their ``||r||^2`` ``rr`` (costs of :meth:`ManyProblems.costs`; a stacked run keeps no step
        norms)."""
        self.record(idx, X, sp.costs(idx, X, r, checked=False))

    def fit(self, r_at_x) -> BatchFit:
        return BatchFit(self.x, self.status, self.reason, self.iterations, r_at_x, self.history, self.best_x,
                        self.best_cost, self.nonfinite)


class OneRun(BatchRun):
    """:class:`BatchRun` of one problem over the solve's :class:`HistoryRecorder` (which holds the
    start, its best iterate and the per-iteration records with step norms and validation errors).
    Its iterates, masks, costs and step norms are those of :class:`OneProblem` (the problem's own
    arrays, scalars)."""

    def __init__(self, recorder, x0):
        self.recorder = recorder
        self.x = np.array(x0, dtype=float)
        self.status, self.reason = [None], [None]
        self.iterations = np.zeros(1, dtype=int)
        self.nonfinite = np.zeros(1, dtype=bool)
        self.evaluated = None

    def stop(self, idx, where, status, reason, it, X=None, evaluated=None):
        if not where:
            return True
        if evaluated is not None:
            self.evaluated = evaluated
        self.status[0], self.reason[0], self.iterations[0] = status, reason, it
        if X is not None:
            self.x = X  # (the iteration makes new iterates, never changes one in place)
        return False

    def record(self, idx, X, cost, steps=None):
        if len(idx):
            self.recorder.record(X, cost, 0.0 if steps is None else steps)

    def record_step(self, sp, idx, X, r, rr, step_z):
        """(the cost of :func:`~optcal.solvers.space.iteration_cost`, ``rr / 2`` for the linear loss,
        and the step's norm in internal units, :meth:`ScaledSpace.x_norm`)"""
        cost = iteration_cost(sp.problem, X, r) if sp.robust else 0.5 * rr
        self.recorder.record(X, cost, sp.space.x_norm(step_z))

    def best(self, idx):
        return self.recorder.best_x

    def solution(self, stats=None, evaluated=None) -> Solution:
        """The problem's :class:`Solution`."""
        return Solution(self.x, self.status[0], self.reason[0], int(self.iterations[0]), stats or {},
                        evaluated=evaluated)


def running(keep, *arrays):
    """``arrays`` restricted to the problems of the mask ``keep`` (the arrays themselves when all
    are kept; ``None`` stays ``None``). One problem's scalar mask: all, or none (empty arrays; its
    scalars stay as they are, the iteration ends)."""
    if not isinstance(keep, np.ndarray):
        return arrays if keep else tuple(a[:0] if isinstance(a, np.ndarray) else a for a in arrays)
    return arrays if every(keep) else tuple(None if a is None else a[keep] for a in arrays)


def some(mask) -> bool:
    """``mask.any()`` of a mask ``(k,)`` (of one entry: the entry, without a reduction's cost)."""
    return bool(mask[0]) if len(mask) == 1 else bool(mask.any())


def every(mask) -> bool:
    """``mask.all()`` of a mask ``(k,)`` (of one entry: the entry)."""
    return bool(mask[0]) if len(mask) == 1 else bool(mask.all())


def row_dot(a, b):
    """Dot products along the last axis (``(..., n) -> (...)``)."""
    return np.einsum("...j,...j->...", a, b)


def norms(a):
    """Euclidean norms along the last axis."""
    return np.sqrt(row_dot(a, a))


def finite_rows(a):
    """``(K,)``: every entry of ``a[k]`` is finite."""
    return np.isfinite(a.reshape(len(a), -1).sum(axis=1))


def small_steps(step, x, tol):
    """:func:`optcal.solvers.space.small_step` of each step (last axis)."""
    return norms(step) <= tol * (norms(x) + tol)


class ManyProblems:
    """The stack of a :class:`~optcal.problem.stacked.StackedProblem`: ``K`` problems, start
    ``x = 0``, no robust loss; reductions by ``einsum`` over the last axis, so each problem's value
    is its own slice's (the same in a stack of one or of fifty)."""

    many = True
    robust = False  # so no IRLS weights: the solvers ask ``weights`` only when ``robust``
    halvings = (2, 8)
    """Armijo step lengths evaluated per problem in one call: first 2, doubling up to 8."""

    def __init__(self, stacked):
        self.problem = stacked
        self.K, self.n_x = stacked.K, stacked.n_x
        self.roundoff = stacked.roundoff
        self.shared_poses = stacked.shared_poses
        self.scales = stacked.scales

    # scaled coordinates z = x / s (no constraints in a stack)
    def z0(self):
        return np.zeros((self.K, self.n_x))

    def x_of(self, Z):
        return Z * self.scales

    def start_z(self, rw=None):
        r, J = self.problem.at_start()
        return r, J * self.scales

    def residual_z(self, idx, Z, rw=None, jacobian=False):
        if not jacobian:
            return self.problem.residual(idx, Z * self.scales)
        r, J = self.problem.residual(idx, Z * self.scales, jacobian=True)
        return r, J * self.scales

    def x0(self):
        return np.zeros((self.K, self.n_x))

    def start(self, rw=None):
        """``(r, J)`` at the start, ``(K, m)`` and ``(K, m, n_x)``."""
        return self.problem.at_start()

    def residual(self, idx, X, rw=None, jacobian=False):
        return self.problem.residual(idx, X, jacobian)

    dots = staticmethod(row_dot)
    norms = staticmethod(norms)
    sqrt = staticmethod(np.sqrt)
    small_steps = staticmethod(small_steps)
    some = staticmethod(some)
    every = staticmethod(every)
    no = staticmethod(np.logical_not)
    finite_values = staticmethod(np.isfinite)  # of per-problem values
    lesser = staticmethod(np.minimum)

    @staticmethod
    def scaled(alpha, v):
        """Each problem's row of ``v`` ``(k, n)`` times its ``alpha`` ``(k,)``."""
        return alpha[:, None] * v

    @staticmethod
    def finite(*arrays):
        """``(K,)``: every entry of each problem's slice of each array is finite."""
        ok = finite_rows(arrays[0])
        for a in arrays[1:]:
            ok &= finite_rows(a)
        return ok

    def roundoffs(self, idx):
        """Round-off sizes of the data residuals of the problems ``idx`` ``(k,)``."""
        return self.roundoff[idx]

    @staticmethod
    def each(value, n: int):
        """``value`` for each of ``n`` problems ``(n,)``."""
        return np.full(n, value)

    @staticmethod
    def vector(v):
        """Per-problem values as an array ``(k,)`` (already one)."""
        return v

    lanes = vector
    """An array ``(k,)`` as per-problem values (itself)."""

    def costs(self, idx, X, r, checked=True):
        """``1/2 ||r_k||^2`` (``checked``: infinite where ``r_k`` is not finite)."""
        cost = 0.5 * row_dot(r, r)
        if checked:
            cost[~finite_rows(r)] = np.inf
        return cost


class OneProblem:
    """The stack of one :class:`~optcal.problem.CalibrationProblem` (``K = 1``) from ``x0``: the
    problem's own arrays, without the stack's leading axis (``x`` ``(n_x,)``, ``r`` ``(m,)``, ``J``
    ``(m, n_x)``), its own evaluations (robust weights included; with ``space``, a
    :class:`~optcal.solvers.space.ScaledSpace`, in scaled coordinates and blockwise-reduced rows
    where a Jacobian is evaluated, as :meth:`ScaledSpace.reduced_residual_and_jacobian`) and the
    reductions of a single solve (:func:`optcal.solvers.space.norm`, ``float(a @ b)``,
    :func:`~optcal.solvers.space.all_finite`, :func:`~optcal.solvers.space.iteration_cost`). Its
    per-problem values are scalars (a float or a bool, and so are the masks and tests made of
    them: no array operation per value); a reduction over leading axes (the halvings of a line
    search, which stack their points) is an array of them."""

    many = False
    K = 1
    shared_poses = False
    halvings = (1, 1)

    def __init__(self, problem, x0, space=None):
        self.problem = problem
        self._x0 = np.asarray(x0, dtype=float)
        self.n_x = problem.n_x
        self.robust = problem.formulation.is_robust
        self.space = space
        self.roundoff = problem.roundoff_residual_norm()  # data only: no evaluation
        if space is not None:
            self.x_of = space.x  # scaled coordinates z of the space: x = N z

    def x0(self):
        return self._x0.copy()

    def start(self, rw=None):
        return self.residual(None, self._x0, rw, jacobian=True)

    def residual(self, idx, X, rw=None, jacobian=False):
        p = self.problem
        return p.residual_and_jacobian(X, rw) if jacobian else p.residual(X, rw)

    def weights(self, idx, X):
        return self.problem.robust_weights(X)

    def z0(self):
        return self.space.z(self._x0)

    def start_z(self, rw=None):
        return self.residual_z(None, self.z0(), rw, jacobian=True)

    def residual_z(self, idx, Z, rw=None, jacobian=False):
        if Z.ndim == 2:  # stacked points (halvings): their residuals stacked
            return self.residual_z(idx, Z[0], None if rw is None else rw[0])[None]
        space = self.space
        return space.reduced_residual_and_jacobian(Z, rw) if jacobian else space.residual(Z, rw)

    def roundoffs(self, idx):
        return self.roundoff

    @staticmethod
    def each(value, n: int):
        return value

    @staticmethod
    def vector(v):
        return np.array([v])

    @staticmethod
    def lanes(a):
        return a[0].item()

    @staticmethod
    def dots(a, b):
        if a.ndim == 1:
            return float(a @ b)
        rows = a.reshape(-1, a.shape[-1]), b.reshape(-1, b.shape[-1])
        return np.array([float(u @ v) for u, v in zip(*rows)]).reshape(a.shape[:-1])

    norms = staticmethod(norm)  # of its vectors
    finite = staticmethod(all_finite)
    sqrt = staticmethod(math.sqrt)  # (norm = sqrt of the dot product, as optcal.solvers.space.norm)
    some = every = staticmethod(bool)  # of one scalar mask: itself
    no = staticmethod(operator.not_)
    finite_values = staticmethod(math.isfinite)
    lesser = staticmethod(min)
    scaled = staticmethod(operator.mul)  # its step times its scalar

    def costs(self, idx, X, r, checked=True):
        return float(iteration_cost(self.problem, X, r)) if not checked or all_finite(r) else math.inf

    def small_steps(self, step, x, tol):
        if step.ndim == 1:
            return small_step(step, x, tol)
        return _row_norms(step) <= tol * (_row_norms(x) + tol)


def _row_norms(a):
    """:func:`optcal.solvers.space.norm` of each vector along the last axis."""
    return np.array([norm(u) for u in a.reshape(-1, a.shape[-1])]).reshape(a.shape[:-1])
