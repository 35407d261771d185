"""How often a solve evaluates the model: once per iteration plus the start, nothing more.

A counting wrapper on the problem's back end counts whole-data evaluations (a block iteration
counts once). The statistics and checks of the result (cost, per-pose errors, the noise check,
residual statistics) and the start's history entry re-read remembered residuals.
"""
from __future__ import annotations

import numpy as np
import pytest

from optcal.data import MeasurementSet, simulate_measurements
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout, load_robot
from optcal.problem import CalibrationProblem
from optcal.problem.backends import MEMO_SIZE
from optcal.solvers import Status, get_solver
from optcal.solvers import gauss_newton

from ..conftest import ROBOTS

ROBOT = load_robot(ROBOTS / "zhang2022_6r.yaml")


def _problem(m, backend="auto", measure="position", seed=0):
    layout = ParameterLayout.for_robot(ROBOT)
    Q = uniform_poses(ROBOT, m, seed)
    dp = np.random.default_rng(seed).normal(0, 1e-3, layout.n)
    ms = simulate_measurements(layout, Q, dp, rotations=measure == "pose")
    pos = ms.positions + np.random.default_rng(seed + 1).uniform(-0.05, 0.05, ms.positions.shape)
    return CalibrationProblem(layout, MeasurementSet(ms.q, pos, ms.rotations, source="sim"), measure,
                              "reduced", backend=backend)


class Counter:
    """Counts the back end's evaluations of the whole data, by kind."""

    def __init__(self, backend):
        self.jacobian = self.residual = 0
        blocks, residual, both = backend._blocks, backend._residual, backend._residual_and_jacobian

        def count_blocks(p, jacobian):
            if jacobian:
                self.jacobian += 1
            else:
                self.residual += 1
            yield from blocks(p, jacobian)

        def count_residual(p):
            self.residual += 1
            return residual(p)

        def count_both(p):
            self.jacobian += 1
            return both(p)

        backend._blocks, backend._residual, backend._residual_and_jacobian = count_blocks, count_residual, count_both


@pytest.mark.parametrize("m", [60, 1500])  # whole rows, blockwise reduction
@pytest.mark.parametrize("backend", ["casadi-c", "numpy"])
def test_a_solve_evaluates_once_per_iteration_plus_the_start(m, backend):
    problem = _problem(m, backend)
    solver = get_solver("gauss-newton")
    solver.solve(problem)  # warm-up (maps, analysis)
    count = Counter(problem._backend)
    res = solver.solve(problem)
    assert res.status is Status.CONVERGED
    # a Jacobian at the start and after every step but the last, the last step's residual; the
    # history's start entry, the cost, the noise check and the statistics evaluate nothing
    assert count.jacobian <= res.iterations
    assert count.jacobian + count.residual <= res.iterations + 1
    assert len(res.history) == res.iterations + 1
    before = (count.jacobian, count.residual)
    assert res.residual.rms > 0 and np.isfinite(res.cost)
    problem.raw_residual(res.x)  # remembered
    assert (count.jacobian, count.residual) == before


def test_the_result_is_the_same_with_the_round_off_floor_test_disabled(monkeypatch):
    """The round-off-floor stop ends at the point that iterating to the step tolerance reaches,
    to round-off (same status, parameters within 1e-8 relative, cost within 1e-12)."""
    problem = _problem(600, seed=3)
    solver = get_solver("gauss-newton")
    fast = solver.solve(problem)
    monkeypatch.setattr(gauss_newton, "at_roundoff_floor", lambda *a, **k: False)
    slow = solver.solve(problem)
    assert fast.status is slow.status is Status.CONVERGED
    assert fast.iterations <= slow.iterations
    np.testing.assert_allclose(fast.x, slow.x, rtol=0, atol=1e-8 * np.abs(slow.x).max())
    assert abs(fast.cost - slow.cost) <= 1e-12 * slow.cost


def test_the_memo_keeps_the_last_evaluations_read_only():
    problem = _problem(100, "casadi-c")
    xs = [np.random.default_rng(i).normal(0, 1e-3, problem.n_x) for i in range(MEMO_SIZE + 1)]
    count = Counter(problem._backend)
    raws = [problem.raw_residual(x).copy() for x in xs]
    assert count.residual == len(xs)
    for x, raw in zip(xs[1:], raws[1:]):  # the newest MEMO_SIZE are remembered
        assert np.array_equal(problem.raw_residual(x), raw)
    assert count.residual == len(xs)
    assert np.array_equal(problem.raw_residual(xs[0]), raws[0])  # evaluated again
    assert count.residual == len(xs) + 1
    with pytest.raises(ValueError):
        problem.raw_residual(xs[0])[0, 0] = 1.0


@pytest.mark.parametrize("backend", ["casadi", "casadi-c", "numpy"])
@pytest.mark.parametrize("measure", ["position", "pose"])
def test_a_residual_has_the_same_bits_with_or_without_its_jacobian(backend, measure):
    """The memo may hand out a residual computed with the Jacobian where one without was asked
    for: both are the same numbers (generated C without floating-point contraction)."""
    problem = _problem(300, backend, measure)
    be = problem._backend
    p = problem.kinematic(np.random.default_rng(4).normal(0, 1e-3, problem.n_x))
    alone = be._residual(p)
    with_jacobian = be._residual_and_jacobian(p)[0]
    blockwise = np.concatenate([r.copy() for _, _, r, _ in be._blocks(p, True)])
    assert np.array_equal(alone, with_jacobian) and np.array_equal(alone, blockwise)
