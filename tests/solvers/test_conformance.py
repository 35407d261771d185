"""Solver conformance: every registered solver on the same paper problems (see conformance.py).

Acceptance (issue 4): ``reduced`` recovers every identifiable combination to 1e-6 and predicts
held-out positions to 1e-6 mm with every solver; ``constrained`` equals ``reduced``;
``regularized`` with a small lambda and ``bounded`` with loose bounds land within 1e-3 of it;
every solver agrees with every other one on the same problem. Unsupported pairs raise a
SolverError naming the solver and the formulation.
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from optcal.errors import SolverError
from optcal.problem import KINDS, Formulation
from optcal.solvers import Status, solver_class, solver_names

from .conformance import (COMBINATION_TOL, HELD_OUT_TOL, LOOSE_BOUND, NEAR_TOL, SMALL_LAMBDA,
                          combination_error, held_out_error, paper_case)

SOLVERS = solver_names()
FULL_TOL = 1e-4  # rank-deficient problem: NLP/SCP back ends stop ~2e-5 away (measured)
# gauss-newton and levenberg-marquardt take minimum-norm steps at the analysis' rank (issue 11):
# they split d2 + d3 = 0.62 as d2 = d3 = 0.31 and never move the near-null direction d2 - d3, which
# the true alpha errors separate at second order only (0.31 mm x ~1e-3 rad): 1.9e-4 away (measured).
MIN_NORM_SOLVERS = ("gauss-newton", "levenberg-marquardt")
MIN_NORM_FULL_TOL = 5e-4
FORMULATIONS = {
    "full": Formulation("full"),
    "reduced": Formulation("reduced"),
    "constrained": Formulation("constrained"),
    "regularized": Formulation("regularized", lam=SMALL_LAMBDA),
    "bounded": Formulation("bounded", bounds=LOOSE_BOUND),
}
_problems: dict = {}
_results: dict = {}


def _supports(name) -> tuple[str, ...]:
    """The formulations solver ``name`` declares (all solvers of optcal's dependencies are installed)."""
    return tuple(solver_class(name).supports)


# pairs generated from the solvers' own declarations, so no test is collected for a pair that
# does not apply (those are checked to raise, in test_unsupported_pairs_raise)
SUPPORTING = {kind: [n for n in SOLVERS if kind in _supports(n)] for kind in KINDS}
PARTIAL = [n for n in SOLVERS if set(KINDS) - set(_supports(n))]


def _cls(name):
    try:
        cls = solver_class(name)
    except SolverError as exc:
        pytest.skip(f"{exc}")
    if not cls.available():
        pytest.skip(f"solver '{name}' needs {', '.join(cls.missing_modules())}")
    return cls


def solve(name, kind):
    """Result of solver ``name`` on the paper problem (reduced truth) in formulation ``kind``."""
    cls = _cls(name)
    if kind not in cls.supports:
        pytest.skip(f"solver '{name}' does not support {kind}")
    if kind not in _problems:
        _problems[kind] = paper_case().problem(FORMULATIONS[kind])
    key = (name, kind)
    if key not in _results:
        _results[key] = cls().solve(_problems[kind], {"max_iter": 200})
    return _results[key]


@pytest.mark.parametrize("name", SOLVERS)
def test_reduced_recovers_combinations_and_held_out_positions(name):
    case = paper_case()
    res = solve(name, "reduced")
    assert res.status is Status.CONVERGED, res.reason
    err = combination_error(res, case.true_combinations)
    assert err < COMBINATION_TOL, f"{name}: combination error {err:.3g}"
    ho = held_out_error(res, case.held_out())
    assert ho < HELD_OUT_TOL, f"{name}: held-out error {ho:.3g} mm"
    # the reduced variables ARE the combinations; redundant parameters stay exactly 0
    for dropped in case.analysis.dropped:
        assert res.parameters[dropped] == 0.0


@pytest.mark.parametrize("name", SUPPORTING["constrained"])
def test_constrained_equals_reduced(name):
    red, con = solve(name, "reduced"), solve(name, "constrained")
    assert con.status is Status.CONVERGED, con.reason
    np.testing.assert_allclose(con.layout.to_file(con.dp), red.layout.to_file(red.dp), atol=COMBINATION_TOL)
    # the constraints hold: the redundant parameters are 0
    assert max(abs(con.parameters[d]) for d in paper_case().analysis.dropped) < 1e-9


@pytest.mark.parametrize("name, kind", [(n, k) for k in ("regularized", "bounded") for n in SUPPORTING[k]])
def test_regularized_and_bounded_land_near_reduced(name, kind):
    case = paper_case()
    red, res = solve(name, "reduced"), solve(name, kind)
    assert res.status is Status.CONVERGED, res.reason
    diff = max(abs(res.combinations[k] - red.combinations[k]) for k in case.analysis.kept)
    assert diff < NEAR_TOL, f"{name} {kind}: combinations differ from reduced by {diff:.3g}"
    assert held_out_error(res, case.held_out()) < NEAR_TOL


@pytest.mark.parametrize("name", SOLVERS)
def test_full_recovers_combinations(name):
    """Rank deficient on purpose: the redundant split is arbitrary, the combinations are not.

    Exception by design: ``paper`` keeps the Jacobian of the nominal robot (the paper's error
    model), so its iterates stay in that Jacobian's row space, where no exact fit exists once
    the redundancy is only first order; it lands ~2e-3 away (the paper's Table 4 behaviour,
    tested in test_paper.py).
    """
    case = paper_case()
    res = solve(name, "full")
    assert res.status in (Status.CONVERGED, Status.MAX_ITERATIONS), res.reason
    tol = 1e-2 if name == "paper" else MIN_NORM_FULL_TOL if name in MIN_NORM_SOLVERS else FULL_TOL
    assert combination_error(res, case.true_combinations) < tol
    assert held_out_error(res, case.held_out()) < tol


@pytest.mark.parametrize("kind", KINDS)
def test_solvers_agree(kind):
    """Pairwise agreement of the combinations of every solver that takes ``kind``."""
    results = {}
    for name in SOLVERS:
        try:
            cls = solver_class(name)
        except SolverError:
            continue
        if cls.available() and kind in cls.supports and not (kind == "full" and name == "paper"):
            results[name] = solve(name, kind)  # paper on full: by design elsewhere (test_paper.py)
    if len(results) < 2:
        pytest.skip(f"fewer than two solvers take {kind}")
    tol = {"reduced": COMBINATION_TOL, "constrained": COMBINATION_TOL, "full": MIN_NORM_FULL_TOL}.get(kind, NEAR_TOL)
    kept = paper_case().analysis.kept
    for (a, ra), (b, rb) in itertools.combinations(results.items(), 2):
        diff = max(abs(ra.combinations[k] - rb.combinations[k]) for k in kept)
        assert diff < tol, f"{kind}: {a} and {b} differ by {diff:.3g}"


def test_some_solvers_take_every_formulation():
    assert set(SOLVERS) - set(PARTIAL) >= {"scipy", "ipopt", "sqp", "cvxpy", "clarabel"}


@pytest.mark.parametrize("name", PARTIAL)
def test_unsupported_pairs_raise(name):
    cls = _cls(name)
    unsupported = [k for k in KINDS if k not in cls.supports]
    for kind in unsupported:
        problem = paper_case().problem(FORMULATIONS[kind])
        with pytest.raises(SolverError, match=f"solver '{name}' does not support the {kind} formulation"):
            cls().solve(problem)


@pytest.mark.parametrize("name", SOLVERS)
def test_result_is_immutable_and_finite(name):
    res = solve(name, "reduced")
    with pytest.raises(ValueError):
        res.x[0] = 1.0
    with pytest.raises(TypeError):
        res.parameters["d1"] = 1.0
    with pytest.raises(AttributeError):
        res.status = Status.DIVERGED
    assert np.all(np.isfinite(res.dp))
    assert res.iterations >= 1 and len(res.history) >= 2
    assert res.history[0].iteration == 0 and res.history[-1].cost <= res.history[0].cost
