"""The one set of checkers (:mod:`optcal.checks`): each returns the value or raises ONE line
naming the input and the field (or row and column, or option)."""
from __future__ import annotations

import pytest

from optcal import checks
from optcal.checks import Checks, check_count, option_integer, option_number
from optcal.errors import DataError, ModelError, ProblemError, where

C = Checks("problem file", "p.yaml", ProblemError)


@pytest.mark.parametrize("call, message", [
    (lambda: C.number("1", "noise"), "field 'noise': expected a finite number, got '1'"),
    (lambda: C.number(float("nan"), "noise"), "field 'noise': expected a finite number, got nan"),
    (lambda: C.number(2e9, "noise"), "field 'noise': |2e+09| is larger than 1e+09; check the units"),
    (lambda: C.number(-1, "noise.sigma", lo=0.0), "field 'noise.sigma': expected a number >= 0, got -1"),
    (lambda: C.number(0, "lam", lo=0.0, lo_open=True), "field 'lam': expected a positive number, got 0"),
    (lambda: C.number(3, "margin", hi=1.0), "field 'margin': expected a number <= 1, got 3"),
    (lambda: C.number(1, "holdout", lo=0.0, lo_open=True, hi=0.9), "field 'holdout': expected a number in (0, 0.9], got 1"),
    (lambda: C.positive(0, "scale"), "field 'scale': expected a positive number, got 0"),
    (lambda: C.integer(True, "trials"), "field 'trials': expected an integer, got True"),
    (lambda: C.integer(0, "trials", lo=1), "field 'trials': expected an integer >= 1, got 0"),
    (lambda: C.integer(9, "trials", hi=5), "field 'trials': expected an integer <= 5, got 9"),
    (lambda: C.integer(9, "trials", lo=1, hi=5), "field 'trials': expected an integer from 1 to 5, got 9"),
    (lambda: C.choice("x", "measure", ("position", "pose")), "field 'measure': expected one of position, pose, got 'x'"),
    (lambda: C.boolean("yes", "figures"), "field 'figures': expected true or false, got 'yes'"),
    (lambda: C.string(" ", "name"), "field 'name': expected a non-empty single-line string, got ' '"),
    (lambda: C.items([], "grid", maximum=3), "field 'grid': expected a non-empty list of values, got []"),
    (lambda: C.items([1] * 4, "grid", maximum=3), "field 'grid': 4 entries, at most 3"),
    (lambda: C.items([1, 2], "xyz", length=3, what="numbers"), "field 'xyz': expected a list of 3 numbers, got [1, 2]"),
    (lambda: C.numbers([1, "a", 3], "xyz"), "field 'xyz': expected a finite number, got 'a'"),
    (lambda: C.interval([3], "limits"), "field 'limits': expected [lo, hi], got [3]"),
    (lambda: C.interval([3, 1], "limits"), "field 'limits': lower limit 3 is above upper limit 1"),
    (lambda: C.mapping(5, "noise", ("a",)), "field 'noise': expected a mapping, got 5"),
    (lambda: C.mapping({"a": 1, "b": 2}, "noise", ("a",)), "field 'noise.b': unknown key (allowed: a)"),
    (lambda: C.mapping({}, "noise", ("a",), required=("a",)), "field 'noise.a': missing"),
    (lambda: C.names(["d1", "d9"], "keep", ("d1", "d2")), "field 'keep': unknown parameter 'd9' (known: d1, d2)"),
])
def test_each_checker_raises_one_line_naming_the_field(call, message):
    with pytest.raises(ProblemError) as err:
        call()
    assert str(err.value) == f"problem file 'p.yaml', {message}"


def test_good_values_come_back_converted():
    assert C.number(2, "x", lo=0.0) == 2.0 and isinstance(C.number(2, "x"), float)
    assert C.number("1e-3", "x") == 1e-3  # YAML 1.1 reads 1e-3 as a string
    assert C.integer(3, "n", lo=1, hi=3) == 3
    assert C.choice("pose", "m", ("position", "pose")) == "pose"
    assert C.string("  a b ", "name") == "a b"
    assert C.items((1, 2), "grid", maximum=2) == [1, 2]
    assert C.numbers([1, 2, 3], "xyz") == (1.0, 2.0, 3.0)
    assert C.interval([-1, 2], "limits") == (-1.0, 2.0)
    assert C.names(("d2",), "keep", ("d1", "d2")) == ("d2",)
    assert check_count(5, "--poses", 10, ProblemError) == 5


def test_bound_checks_add_their_location_parts():
    robot = Checks("robot file", "r.yaml", ModelError).at(joint=2)
    with pytest.raises(ModelError, match=r"^robot file 'r.yaml', joint 2, field 'd': expected a finite number, got 'x'$"):
        robot.number("x", "d")
    with pytest.raises(ModelError, match=r"^robot file 'r.yaml', joint 2, field 'gamma': unknown key \(allowed: d, a\)$"):
        robot.mapping({"gamma": 1}, None, ("d", "a"))


@pytest.mark.parametrize("cell, message", [
    ("nan", "expected a finite number, got 'nan'"),
    ("", "expected a finite number, got ''"),
    ("1_203.5", "expected a finite number, got '1_203.5'"),
    ("\u0661\u0662", "expected a finite number, got '\u0661\u0662'"),
    ("1e12", "|1e+12| is larger than 1e+09; check the units"),
])
def test_numbers_typed_as_text_name_row_and_column(cell, message):
    loc = where("measurement file", "d.csv", row=3, column="q2")
    with pytest.raises(DataError) as err:
        checks.number_text(cell, loc, DataError)
    assert str(err.value) == f"measurement file 'd.csv', row 3, column 'q2': {message}"
    assert checks.number_text(" -2.5 ", loc, DataError) == -2.5


def test_integers_typed_as_text():
    loc = where("UR calibration file", "c.conf", line=4, field="calibration_status")
    assert checks.integer_text(" 2 ", loc, DataError) == 2
    for bad in ("2.0", "two", "1_0", "", "9" * 50):
        with pytest.raises(DataError, match=r"^UR calibration file 'c.conf', line 4, field 'calibration_status': "
                                            r"expected an integer, got "):
            checks.integer_text(bad, loc, DataError)


def test_where_orders_the_location_parts():
    assert where("f", "a", line=2, field="k") == "f 'a', line 2, field 'k'"
    assert where("f", "a", row=3, column="x") == "f 'a', row 3, column 'x'"
    assert where("f", joint=1, field="d") == "f, joint 1, field 'd'"


@pytest.mark.parametrize("call, message", [
    (lambda: option_number("x", "--bound"), "option --bound: expected a finite number, got 'x'"),
    (lambda: option_number("nan", "--bound"), "option --bound: expected a finite number, got 'nan'"),
    (lambda: option_number("0", "--bound", lo=0.0, lo_open=True), "option --bound: expected a positive number, got '0'"),
    (lambda: option_number("2e9", "--bound"), "option --bound: |2e+09| is larger than 1e+09; check the units"),
    (lambda: option_number(2.0, "rtol", lo=0.0, lo_open=True, hi=1.0), "option --rtol: expected a number in (0, 1], got 2.0"),
    (lambda: option_integer("1.5", "--count"), "option --count: expected an integer, got '1.5'"),
    (lambda: option_integer("0", "--count", lo=1), "option --count: expected an integer >= 1, got '0'"),
    (lambda: option_integer("9", "--count", lo=1, hi=5), "option --count: expected an integer from 1 to 5, got '9'"),
    (lambda: check_count(11, "--poses", 10, ProblemError), "option --poses: expected an integer from 1 to 10, got 11"),
])
def test_options_are_named_option_dash_dash(call, message):
    with pytest.raises(ProblemError) as err:
        call()
    assert str(err.value) == message


def test_option_values_come_back_typed():
    assert option_integer("3", "--count", lo=1) == 3 and option_integer(3, "--count") == 3
    assert option_number("0.25", "--margin") == 0.25 and option_number(3, "--margin") == 3.0
    with pytest.raises(ProblemError, match=r"^option --count: expected an integer, got 2.0$"):
        option_integer(2.0, "--count")
    assert checks.option("--keep") == checks.option("keep") == "option --keep"


def test_file_checker_resolves_relative_to_the_input(tmp_path):
    (tmp_path / "robot.yaml").write_text("x")
    c = Checks("problem file", tmp_path / "p.yaml", ProblemError)
    assert c.file("robot.yaml", "robot") == tmp_path / "robot.yaml"
    with pytest.raises(ProblemError, match=r"field 'robot': file not found: 'nowhere.yaml' \(paths are relative "
                                           r"to the problem file\)$"):
        c.file("nowhere.yaml", "robot")
    with pytest.raises(ProblemError, match=r"field 'robot': '\.' is not a regular file"):
        c.file(".", "robot")
