"""Every back end validates its extra options (``SolveOptions.extra``): an unknown key or a bad
value is a one-line SolverError before any work, and a declared option is accepted."""
from __future__ import annotations

import pytest

from optcal.errors import SolverError
from optcal.solvers import available_solvers, get_solver, solver_class

from .test_nlp_solvers import problem

NAMES = sorted(available_solvers())


@pytest.mark.parametrize("name", NAMES)
def test_a_typo_in_the_options_is_refused_naming_the_known_ones(name):
    known = ", ".join(sorted(solver_class(name).declared_options()))
    with pytest.raises(SolverError) as err:
        get_solver(name).solve(problem(), {"extra": {"rcnod": 1e-9}})
    assert str(err.value) == f"solver '{name}', option 'rcnod': unknown (known: {known})"


@pytest.mark.parametrize("name, extra, message", [
    ("gauss-newton", {"rcond": -1}, "solver 'gauss-newton', option 'rcond': expected a positive number, got -1"),
    ("levenberg-marquardt", {"mu0": "big"}, "solver 'levenberg-marquardt', option 'mu0': expected a finite number, got 'big'"),
    ("paper", {"jacobian": "x"}, "solver 'paper', option 'jacobian': expected one of nominal, current, got 'x'"),
    ("scipy", {"method": "newton"}, "solver 'scipy', option 'method': expected one of trf, dogbox, lm, got 'newton'"),
])
def test_a_bad_value_is_one_line(name, extra, message):
    with pytest.raises(SolverError) as err:
        get_solver(name).solve(problem(), {"extra": extra})
    assert str(err.value) == message


@pytest.mark.parametrize("name, extra", [("gauss-newton", {"rcond": 1e-8}), ("levenberg-marquardt", {"mu0": 1e-4}),
                                         ("paper", {"jacobian": "current"}), ("scipy", {"method": "trf"})])
def test_a_declared_option_is_used(name, extra):
    assert get_solver(name).solve(problem(), {"extra": extra, "max_iter": 5}).iterations >= 1
