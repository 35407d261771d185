"""A run that fails (NaN residual, singular step, iteration limit) ends with a status and a finite
best iterate; never an exception, never a NaN in the result or its JSON."""
from __future__ import annotations

import json

import numpy as np
import pytest

from optcal.solvers import Status, get_solver

from .conformance import paper_case

OWN = ["paper", "gauss-newton", "levenberg-marquardt", "scipy"]


class PoisonedProblem:
    """A real problem whose residual is NaN everywhere except at the start ``x0``."""

    def __init__(self, problem):
        self._p = problem

    def __getattr__(self, name):
        return getattr(self._p, name)

    def _bad(self, x):
        return bool(np.any(np.asarray(x) != 0.0))

    def residual(self, x, robust_weights=None):
        r = self._p.residual(x, robust_weights)
        return np.full_like(r, np.nan) if self._bad(x) else r

    def residual_and_jacobian(self, x, robust_weights=None):
        r, J = self._p.residual_and_jacobian(x, robust_weights)
        return (np.full_like(r, np.nan), J) if self._bad(x) else (r, J)

    def reduced_residual_and_jacobian(self, x, robust_weights=None):  # gauss-newton, levenberg-marquardt
        r, J = self._p.reduced_residual_and_jacobian(x, robust_weights)
        return (np.full_like(r, np.nan), J) if self._bad(x) else (r, J)

    def cost(self, x):
        return float("nan") if self._bad(x) else self._p.cost(x)


@pytest.mark.parametrize("name", OWN)
def test_nan_residual_gives_a_status_and_the_start(name):
    problem = PoisonedProblem(paper_case().problem("reduced"))
    res = get_solver(name).solve(problem, {"max_iter": 30})
    assert res.status in (Status.DIVERGED, Status.SOLVER_FAILURE, Status.MAX_ITERATIONS)
    assert not res.converged
    assert np.all(np.isfinite(res.dp)) and np.all(res.dp == 0.0)
    json.dumps(res.to_json(), allow_nan=False)  # strict JSON, no NaN anywhere


@pytest.mark.parametrize("name", OWN)
def test_iteration_limit(name):
    res = get_solver(name).solve(paper_case().problem("reduced"), {"max_iter": 1})
    assert res.status is Status.MAX_ITERATIONS, res.reason
    assert res.iterations == 1 and np.all(np.isfinite(res.dp))
    assert res.history[-1].cost < res.history[0].cost


def test_validation_error_is_recorded_per_iteration():
    case = paper_case()
    res = get_solver("gauss-newton").solve(case.problem("reduced"), {"validation": case.held_out()})
    errors = [h.validation_error for h in res.history]
    assert all(e is not None for e in errors) and errors[-1] < 1e-6 < errors[0]
    assert res.validation is not None and res.validation.max < 1e-6


def test_bad_options():
    from optcal.errors import SolverError

    with pytest.raises(SolverError, match="solver option 'max_iters': unknown"):
        get_solver("paper").solve(paper_case().problem("reduced"), {"max_iters": 3})
    with pytest.raises(SolverError, match="solver option 'x0': expected 19 finite values"):
        get_solver("paper").solve(paper_case().problem("reduced"), {"x0": [0.0, 1.0]})
