"""The ``paper`` solver reproduces the paper's section V findings (Table 4, no noise).

Data: the paper robot with the Table 3 errors, 60 noise-free poses (conformance.py).

What this test saw (and asserts, with margins):

* ``full`` (all 24 parameters, the Jacobian of the nominal robot, plain pinv): the parameters
  outside the redundancy relations come out right (within 2e-3 of Table 3); the redundant
  ones come out wrong exactly as in the paper's Table 4: ``d2 = d3 = 0.31`` (paper
  0.3152 / 0.3152; the pinv splits ``d2 + d3 = 0.62`` evenly), ``theta5 = 0.4026 deg`` and
  ``a5 = 0.0001 mm`` (paper 0.4027 and 0.0001; true 0.04 and 0.54), ``alpha5 = -0.0512``
  (paper -0.0534; true 0.11), ``d5 = theta6 = alpha6 = 0`` (true 0.24, 0.10, 0.10).
* ``reduced`` (the paper's non-redundant model): the combinations ``d3~ = 0.62``,
  ``a5~ = 0.5996`` (paper 0.5975, eq. value 0.5993) and ``alpha5~ = -0.0512`` (paper -0.0534,
  eq. value -0.0518) within 1e-3 of eq. 42 (first-order relations).
* ``full`` with ``jacobian='current'`` (re-linearized at every iterate): on noise-free data the
  "redundant" parameters become identifiable through second-order effects and the true errors
  are recovered to 1e-5, unlike the paper, except ``alpha6`` (no effect on the position at all,
  stays 0). The step then keeps wandering at round-off level (~1e-8, tiny singular values), so
  the run ends at the iteration limit.
"""
from __future__ import annotations

import numpy as np
import pytest

from optcal.solvers import Status, get_solver

from .conformance import TABLE3, combination_error, paper_case

REDUNDANCY_INVOLVED = {"d2", "d3", "d5", "theta5", "theta6", "a5", "alpha5", "alpha6", "d6"}


def _true(name):
    from optcal.model import split_name

    kind, joint = split_name(name)
    return TABLE3[kind][joint - 1]


@pytest.fixture(scope="module")
def full_result():
    return get_solver("paper").solve(paper_case().problem("full", truth="table3"), {"max_iter": 50})


def test_full_identification_reproduces_table4(full_result):
    res = full_result
    p = res.parameters
    seen = ", ".join(f"{k}={p[k]:.4f}" for k in ("d2", "d3", "d5", "theta5", "a5", "alpha5", "d6",
                                                   "theta6", "alpha6"))
    print(f"\npaper solver, full formulation, Table 3 data: {res.status.value}, {res.iterations} "
          f"iterations; {seen}")
    assert res.status is Status.CONVERGED, res.reason
    accurate = [n for n in res.layout.names if n not in REDUNDANCY_INVOLVED]
    worst = max(accurate, key=lambda n: abs(p[n] - _true(n)))
    assert abs(p[worst] - _true(worst)) < 2e-3, f"{worst}: {p[worst]} vs {_true(worst)}"
    # d2 and d3: the pinv splits d2 + d3 = 0.62 evenly (paper: 0.3152 / 0.3152)
    assert abs(p["d2"] - p["d3"]) < 1e-6, seen
    assert abs(p["d2"] + p["d3"] - 0.62) < 1e-2, seen
    assert abs(p["d2"] - _true("d2")) > 0.1 and abs(p["d3"] - _true("d3")) > 0.1, seen
    # theta5 / a5 exchange (paper: 0.4027 deg / 0.0001 mm; true 0.04 / 0.54)
    assert abs(p["theta5"] - 0.4027) < 5e-3 and abs(p["a5"]) < 5e-3, seen
    # the other redundant ones are wrong too
    assert abs(p["alpha5"] - _true("alpha5")) > 0.1, seen
    for name in ("d5", "theta6", "alpha6"):
        assert abs(p[name] - _true(name)) > 0.05, seen
    # ... yet the end-point accuracy is good (paper Fig. 7): held-out error ~1e-3 mm
    from .conformance import held_out_error

    assert held_out_error(res, paper_case().held_out("table3")) < 1e-2


def test_reduced_identification_gives_the_combinations():
    case = paper_case()
    res = get_solver("paper").solve(case.problem("reduced", truth="table3"))
    assert res.status is Status.CONVERGED, res.reason
    c = res.combinations
    print(f"\npaper solver, reduced: d3~={c['d3']:.4f} a5~={c['a5']:.4f} alpha5~={c['alpha5']:.4f}")
    assert abs(c["d3"] - 0.62) < 1e-3
    assert abs(c["a5"] - (0.54 + 85 * 0.04 * np.pi / 180)) < 1e-3
    assert abs(c["alpha5"] - (0.11 - np.degrees(0.24 / 85))) < 1e-3
    assert combination_error(res, case.true_combinations) < 1e-3


def test_relinearized_full_identification_recovers_every_parameter():
    case = paper_case()
    res = get_solver("paper").solve(case.problem("full", truth="table3"),
                                    {"max_iter": 50, "extra": {"jacobian": "current"}})
    zero = {"alpha6"}  # rotation about x6 through the tool point: never moves the position
    assert zero <= set(case.analysis.zero_columns)
    err = max(abs(res.parameters[n] - _true(n)) for n in res.layout.names if n not in zero)
    print(f"\npaper solver, full, jacobian='current': {res.status.value} ({res.reason}), worst error "
          f"{err:.2e} (alpha6 stays {res.parameters['alpha6']})")
    assert err < 1e-5
    assert res.parameters["alpha6"] == 0.0


def test_unknown_jacobian_mode_is_an_error():
    from optcal.errors import SolverError

    with pytest.raises(SolverError, match="option 'jacobian'"):
        get_solver("paper").solve(paper_case().problem("reduced"), {"extra": {"jacobian": "x"}})


@pytest.mark.parametrize("loss", ["linear", "huber"])
def test_paper_stops_at_round_off_steps(loss):
    """Measurements written with 10 digits (the bad-input corpus' good data, 12 poses): the
    nominal-Jacobian iteration reaches steps at the round-off level of the residual, about
    1e-12, above the relative test's ``tol (||x|| + tol)`` for errors of a few tenths: it ran
    to max_iterations at the optimum. Now converged, at the gauss-newton fit."""
    from pathlib import Path

    from optcal.data import read_measurements_csv
    from optcal.model import ParameterLayout, load_robot
    from optcal.problem import CalibrationProblem, Formulation

    good = Path(__file__).resolve().parents[1] / "bad_inputs" / "good"
    robot = load_robot(good / "robot.yaml")
    problem = CalibrationProblem(ParameterLayout.for_robot(robot), read_measurements_csv(good / "data.csv", robot),
                                 "position", Formulation("reduced", loss=loss))
    res = get_solver("paper").solve(problem)
    assert res.status is Status.CONVERGED, res.reason
    ref = get_solver("gauss-newton").solve(problem)
    assert res.cost <= ref.cost * (1 + 1e-6) + 1e-20
