"""The one set of checkers (:mod:`optcal.checks`): each returns the value or raises ONE line
naming the input and the field."""
from __future__ import annotations

import pytest

from optcal.checks import Checks, check_count, finite_number
from optcal.errors import ModelError, ProblemError

C = Checks("problem file", "p.yaml", ProblemError)


@pytest.mark.parametrize("call, message", [
    (lambda: C.number("1", "noise"), "problem file 'p.yaml', field 'noise': expected a finite number, got '1'"),
    (lambda: C.number(float("nan"), "noise"), "field 'noise': expected a finite number, got nan"),
    (lambda: C.number(2e9, "noise"), "field 'noise': |2e+09| is larger than 1e+09; check the units"),
    (lambda: C.number(-1, "noise.sigma", lo=0.0), "field 'noise.sigma': expected a number >= 0, got -1"),
    (lambda: C.number(0, "lam", lo=0.0, lo_open=True), "field 'lam': expected a number > 0, got 0"),
    (lambda: C.number(3, "margin", hi=1.0), "field 'margin': expected a number <= 1, got 3"),
    (lambda: C.positive(0, "scale"), "field 'scale': expected a positive number, got 0"),
    (lambda: C.integer(True, "trials"), "field 'trials': expected an integer, got True"),
    (lambda: C.integer(0, "trials", lo=1), "field 'trials': expected an integer >= 1, got 0"),
    (lambda: C.integer(9, "trials", hi=5), "field 'trials': expected an integer <= 5, got 9"),
    (lambda: C.choice("x", "measure", ("position", "pose")), "field 'measure': expected one of position, pose, got 'x'"),
    (lambda: C.boolean("yes", "figures"), "field 'figures': expected true or false, got 'yes'"),
    (lambda: C.string(" ", "name"), "field 'name': expected a non-empty single-line string, got ' '"),
    (lambda: C.items([], "grid", maximum=3), "field 'grid': expected a non-empty list of values, got []"),
    (lambda: C.items([1] * 4, "grid", maximum=3), "field 'grid': 4 entries, at most 3"),
    (lambda: C.mapping({"a": 1, "b": 2}, "noise", ("a",)), "field 'noise.b': unknown key (allowed: a)"),
    (lambda: C.mapping({}, "noise", ("a",), required=("a",)), "field 'noise.a': missing"),
])
def test_each_checker_raises_one_line_naming_the_field(call, message):
    with pytest.raises(ProblemError) as err:
        call()
    assert str(err.value).endswith(message) and str(err.value).startswith("problem file 'p.yaml', field ")
    assert "\n" not in str(err.value)


def test_good_values_come_back_converted():
    assert C.number(2, "x", lo=0.0) == 2.0 and isinstance(C.number(2, "x"), float)
    assert C.integer(3, "n", lo=1, hi=3) == 3
    assert C.choice("pose", "m", ("position", "pose")) == "pose"
    assert C.string("  a b ", "name") == "a b"
    assert C.items((1, 2), "grid", maximum=2) == [1, 2]
    assert finite_number("1e-3", "loc", ModelError) == 1e-3  # YAML 1.1 reads 1e-3 as a string
    assert check_count(5, "--poses", 10, ProblemError) == 5


def test_finite_number_and_counts_name_their_location():
    with pytest.raises(ModelError, match=r"^robot file 'r.yaml', joint 2, field 'd': expected a finite number, got 'x'$"):
        finite_number("x", "robot file 'r.yaml', joint 2, field 'd'", ModelError)
    with pytest.raises(ProblemError, match=r"^option --poses: expected an integer from 1 to 10, got 11$"):
        check_count(11, "--poses", 10, ProblemError)


@pytest.mark.parametrize("text, kw, message", [
    ("x", {}, "option --bound: expected a number, got 'x'"),
    ("1.5", {"integer": True}, "option --count: expected an integer, got '1.5'"),
    ("nan", {}, "option --bound: expected a finite number, got 'nan'"),
    ("0", {"positive": True}, "option --bound: expected a positive finite number, got '0'"),
    ("2e9", {"max_abs": 1e9}, "option --bound: |2e+09| is larger than 1e+09"),
    ("0", {"integer": True, "minimum": 1}, "option --count: expected at least 1, got '0'"),
    ("9", {"integer": True, "maximum": 5}, "option --count: expected at most 5, got '9'"),
])
def test_option_numbers_name_the_option(text, kw, message):
    from optcal.checks import option_number

    option = "--count" if kw.get("integer") else "--bound"
    with pytest.raises(ProblemError) as err:
        option_number(text, option, **kw)
    assert str(err.value) == message


def test_option_numbers_come_back_typed():
    from optcal.checks import option_number

    assert option_number("3", "--count", integer=True, minimum=1) == 3
    assert option_number("0.25", "--margin") == 0.25
