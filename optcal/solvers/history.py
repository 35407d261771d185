"""The iteration history of a solve: :class:`IterationRecord` and :class:`HistoryRecorder`."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..problem.statistics import position_error_mean
from .space import all_finite
from .status import SolveOptions


@dataclass(frozen=True)
class IterationRecord:
    """One iteration: cost after it, step norm (internal units), validation mean error or None."""

    iteration: int
    cost: float
    step_norm: float
    validation_error: float | None = None

    def to_dict(self) -> dict:
        """Plain types; non-finite numbers become None (strict JSON)."""
        def fin(v):
            return v if v is not None and math.isfinite(v) else None

        return {"iteration": self.iteration, "cost": fin(self.cost), "step_norm": fin(self.step_norm),
                "validation_error": fin(self.validation_error)}


class HistoryRecorder:
    """Collects :class:`IterationRecord` s and keeps the best finite iterate (lowest cost).

    Iteration 0 is the starting point (:meth:`start`, called by :meth:`Solver.solve` before
    ``_solve``). Its cost is evaluated when the history is first read or extended, i.e. after the
    back end's own first evaluation at the start: the problem's back end then still remembers
    that residual (:class:`optcal.problem.backends.Backend`), so recording the start costs no
    evaluation of its own.
    """

    def __init__(self, problem, options: SolveOptions):
        self.problem = problem
        self.validation = options.validation
        self._records: list[IterationRecord] = []
        self._start = None
        self._best_x = None
        self._best_cost = math.inf

    def start(self, x0) -> None:
        """Record the starting point ``x0`` ``(n_x,)`` as iteration 0 (cost evaluated on demand)."""
        self._records.clear()
        self._start = np.array(x0, dtype=float)

    def _flush(self) -> None:
        if self._start is not None:
            x0, self._start = self._start, None
            self.record(x0, self.problem.cost(x0), 0.0)

    @property
    def records(self) -> list[IterationRecord]:
        """The records so far, iteration 0 first."""
        self._flush()
        return self._records

    def record(self, x, cost: float, step_norm: float = 0.0) -> None:
        """Append the iterate ``x`` ``(n_x,)`` with its cost and step norm."""
        self._flush()
        x = np.asarray(x, dtype=float)
        cost = float(cost)
        finite = all_finite(x)
        val = None
        if self.validation is not None and finite:
            val = position_error_mean(self.problem, x, self.validation)
        self._records.append(IterationRecord(len(self._records), cost, float(step_norm), val))
        if finite and math.isfinite(cost) and cost < self._best_cost:
            self._best_cost, self._best_x = cost, x.copy()

    @property
    def best_x(self):
        """The finite iterate of lowest cost ``(n_x,)``, or None."""
        self._flush()
        return self._best_x

    @property
    def best_cost(self) -> float:
        self._flush()
        return self._best_cost

    @property
    def iterations(self) -> int:
        return max(len(self.records) - 1, 0)
