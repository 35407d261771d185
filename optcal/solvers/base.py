"""The solver interface: the :class:`Solver` base class of every back end.

The pieces it uses live in their own modules: :mod:`.status` (:class:`Status`,
:class:`SolveOptions`, :func:`parse_extra`), :mod:`.history` (:class:`HistoryRecorder`),
:mod:`.result` (:class:`Solution`, :class:`Result`, :func:`make_result`) and :mod:`.space`
(:class:`ScaledSpace`, the step helpers).

Writing a back end
------------------
Subclass :class:`Solver`, set the class attributes and implement :meth:`Solver._solve`::

    class MySolver(Solver):
        name = "mine"                                  # registry name
        supports = frozenset({"reduced", "bounded"})   # Formulation kinds it accepts
        requires = ("somepackage",)                    # modules imported inside _solve
        STATUS_MAP = {"Solve_Succeeded": Status.CONVERGED, ...}   # native -> Status

        def _solve(self, problem, options, recorder):
            import somepackage                         # never at module import time
            x = self.start(problem, options)           # options.x0 or problem.x0
            ...                                        # per iteration:
            recorder.record(x, problem.cost(x), step_norm)
            return Solution(x, Status.CONVERGED, "step below tolerance", iterations)

:meth:`Solver.solve` (do not override) checks the formulation (``SolverError`` for an
unsupported pair or a missing module), records the start as history entry 0 (its cost is
evaluated once the history is read or extended; ``_solve`` records one entry per iteration
after it), times ``_solve``, replaces a non-finite final iterate
by the best recorded one (status ``DIVERGED``), turns ``CONVERGED`` into ``LOCAL_MINIMUM`` when
the fit is far above the measurement noise (:func:`optcal.problem.noise.far_above_noise`; the
same test for every back end), and builds the immutable :class:`Result`
(parameters by name, identifiable combinations, residual statistics, condition number,
standard deviations) with :func:`make_result`. ``_solve`` must not mutate the problem.

What a back end gets from :class:`~optcal.problem.CalibrationProblem` ``problem``:
``x0``, ``n_x``, ``residual(x, robust_weights=None)``, ``residual_and_jacobian(x, ...)``
(``(n_rows,)``, ``(n_rows, n_x)``, regularization rows included), ``data_residual_and_jacobian``,
``objective`` (1/2||r||^2), ``cost`` (robust-loss aware), ``robust_weights(x)`` (IRLS, ``(M,)``),
``lower/upper``, ``constraint_matrix`` (``C x = 0``), ``nullspace``, ``lam``,
``regularization_scaling``, ``column_scales``, ``casadi_model()`` + ``casadi_parameters(...)``
(symbolic model for nlpsol, cached by ``structure_key``), ``to_full(x)``.

Many problems at once: a back end that sets ``batch`` (the formulation kinds it can stack, a
subset of :data:`optcal.problem.stacked.KINDS`) implements :meth:`Solver._solve_batch` on a
:class:`~optcal.problem.stacked.StackedProblem` of ``K`` problems of one structure and returns a
:class:`~optcal.solvers.batch.BatchFit`; callers ask :meth:`Solver.can_batch` and run
:meth:`Solver.solve_batch` (checks, then :func:`finish_batch`, the
epilogue of :meth:`solve` for ``K`` problems). ``paper`` (full, reduced) and ``gauss-newton``
(reduced) declare it.

Robust losses: a back end either runs IRLS itself (weights from ``problem.robust_weights(x)``
at each outer iteration, passed as ``robust_weights=``; optcal's own back ends refresh them at
every iteration) or declares ``robust = False`` and gets a ``SolverError`` for robust
formulations.
"""
from __future__ import annotations

import importlib.util
import time
from types import SimpleNamespace

import numpy as np

from ..errors import SolverError
from ..problem.noise import LENGTH_CEILING, NoiseModel, far_above_noise
from .batch import BatchFit
from .history import HistoryRecorder
from .result import Result, Solution, make_result
from .status import SolveOptions, Status, parse_extra, unavailable

__all__ = ["Solver", "Status", "parse_extra", "unavailable"]  # the last three re-exported for older importers


class Solver:
    """Base class of the solver back ends (see the module docstring).

    Class attributes
    ----------------
    name : str
    supports : frozenset of str
        Formulation kinds accepted.
    requires : tuple of str
        Python modules the back end imports (inside its methods).
    robust : bool
        Whether robust losses (IRLS) are supported.
    STATUS_MAP : dict
        Native status -> :class:`Status`.
    batch : frozenset of str
        Formulation kinds whose problems the back end solves ``K`` at a time
        (:meth:`solve_batch`); empty: one at a time only.
    """

    name: str = ""
    supports: frozenset = frozenset()
    OPTIONS: dict = {}
    """Extra options (``SolveOptions.extra``) the back end reads: ``{key: (default, choices or
    type)}`` (:func:`parse_extra`); every other key is refused."""
    requires: tuple = ()
    robust: bool = True
    STATUS_MAP: dict = {}
    batch: frozenset = frozenset()

    @classmethod
    def declared_options(cls) -> dict:
        """Every extra option the back end reads (:attr:`OPTIONS`, and the common and QP options
        of the convex back ends), ``{key: (default, choices or type)}``."""
        return {**getattr(cls, "COMMON_OPTIONS", {}), **getattr(cls, "QP_OPTIONS", {}), **cls.OPTIONS}

    @classmethod
    def missing_modules(cls) -> list[str]:
        """Required modules that cannot be imported."""
        return [m for m in cls.requires if importlib.util.find_spec(m) is None]

    @classmethod
    def available(cls) -> bool:
        return not cls.missing_modules()

    def map_status(self, native, default: Status = Status.SOLVER_FAILURE) -> Status:
        """:data:`STATUS_MAP` lookup with a default."""
        return self.STATUS_MAP.get(native, default)

    def check(self, problem) -> None:
        """Raise :class:`SolverError` when this back end cannot run ``problem``."""
        kind = problem.kind
        if kind not in self.supports:
            raise SolverError(f"solver '{self.name}' does not support the {kind} formulation "
                              f"(supported: {', '.join(sorted(self.supports))})")
        if problem.formulation.is_robust and not self.robust:
            raise SolverError(f"solver '{self.name}' does not support robust losses "
                              f"(loss '{problem.formulation.loss}')")
        missing = self.missing_modules()
        if missing:
            raise SolverError(unavailable(self.name, missing[0]))

    def solve(self, problem, options=None) -> Result:
        """Identify the errors of ``problem``; never mutates it.

        Parameters
        ----------
        problem : CalibrationProblem
        options : SolveOptions or mapping, optional

        Returns
        -------
        Result
        """
        opts = SolveOptions.coerce(options)
        parse_extra(self.name, opts.extra, self.declared_options())  # unknown keys, bad values: one line
        self.check(problem)
        recorder = HistoryRecorder(problem, opts)
        recorder.start(self.start(problem, opts))
        start = time.perf_counter()
        solution = self._solve(problem, opts, recorder)
        elapsed = time.perf_counter() - start
        return make_result(problem, self.name, solution, recorder, elapsed, opts.validation)

    @classmethod
    def can_batch(cls, kind: str, extra=None) -> bool:
        """Whether :meth:`solve_batch` takes problems of formulation ``kind`` with the back-end
        options ``extra`` (a stacked solve takes none)."""
        return kind in cls.batch and not extra

    def solve_batch(self, stacked, options=None, history=()) -> BatchFit:
        """Identify the errors of the ``K`` problems of ``stacked`` at once; never mutates it.

        Parameters
        ----------
        stacked : StackedProblem
            ``K`` problems of one structure (:mod:`optcal.problem.stacked`).
        options : SolveOptions or mapping, optional
            ``max_iter`` and ``tol`` as for :meth:`solve`; no ``extra`` options, ``x0`` or
            validation set (the start is ``x = 0``).
        history : iterable of int
            Problems whose iterates are kept (:attr:`BatchFit.history`).

        Returns
        -------
        BatchFit
        """
        opts = SolveOptions.coerce(options)
        if not self.can_batch(stacked.kind, opts.extra):  # a back end with a `batch` has `_solve_batch`
            kinds = ", ".join(sorted(self.batch)) or "none"
            raise SolverError(f"solver '{self.name}' does not solve {stacked.kind} problems in a batch"
                              f"{' with options' if opts.extra else ''} (batch: {kinds})")
        return finish_batch(self._solve_batch(stacked, opts, tuple(history)), stacked)

    def start(self, problem, options: SolveOptions) -> np.ndarray:
        """Starting point ``(n_x,)``: ``options.x0`` or ``problem.x0`` (checked)."""
        if options.x0 is None:
            return np.array(problem.x0, dtype=float)
        x0 = np.asarray(options.x0, dtype=float).reshape(-1)
        if x0.shape != (problem.n_x,) or not np.all(np.isfinite(x0)):
            raise SolverError(f"solver option 'x0': expected {problem.n_x} finite values, got shape {x0.shape}")
        return x0.copy()

    def _solve(self, problem, options: SolveOptions, recorder: HistoryRecorder) -> Solution:
        raise NotImplementedError


def finish_batch(fit: BatchFit, stacked) -> BatchFit:
    """What :meth:`Solver.solve` adds to a solution (:func:`optcal.solvers.result.make_result`): a
    non-finite final iterate is replaced by the best recorded one (status ``diverged``); a
    converged fit far above the noise becomes ``local_minimum``
    (:func:`optcal.problem.noise.far_above_noise`). A stacked problem states no noise, so on position
    data that test is "median position error above ``LENGTH_CEILING * L``": fits whose median
    (computed for all at once, the same numbers) is at most that pass without the call. Returns ``fit``."""
    layout, rows = stacked.layout, stacked.rows
    shim = SimpleNamespace(noise=NoiseModel(), layout=layout)
    converged = []
    for k in range(len(fit.x)):
        if fit.nonfinite[k] or not np.isfinite(fit.x[k].sum()):
            fit.x[k] = fit.best_x[k] if np.isfinite(fit.best_cost[k]) else 0.0
            fit.status[k] = Status.DIVERGED
            fit.reason[k] = f"{fit.reason[k]}; non-finite iterate, best iterate returned"
        elif fit.status[k] is Status.CONVERGED:
            converged.append(k)
    if not converged:
        return fit
    pos = np.linalg.norm(fit.r[converged].reshape(len(converged), -1, rows)[:, :, :3], axis=2)
    clear = np.median(pos, axis=1) <= LENGTH_CEILING * layout.robot.characteristic_length()
    for j in np.flatnonzero(~clear):
        k = converged[j]
        why = far_above_noise(shim, fit.x[k], (pos[j], None))
        if why is not None:
            fit.status[k], fit.reason[k] = Status.LOCAL_MINIMUM, f"{fit.reason[k]}; {why}"
    return fit
