"""The vectorized CSV reader gives the row-by-row validator's values bit for bit, or steps aside
(None) so that the validator names the bad row: never a different value, never another message."""
from __future__ import annotations


import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import optcal.data.csv_io as csv_io
from optcal.data.csv_fast import read_numeric_table
from optcal.errors import OptcalError
from optcal.model import load_robot

from ..conftest import GOOD

ROBOT = load_robot(GOOD / "robot.yaml")
ROWS = [line.split(",") for line in (GOOD / "data.csv").read_text().strip().splitlines()]


def _slow(path):
    header, rows = csv_io.read_measurement_rows(path)
    return header, csv_io._parse(rows, header, path, header)


def _outcome(path, monkeypatch, fast: bool):
    if not fast:
        monkeypatch.setattr(csv_io, "read_numeric_table", lambda *a: None)
    try:
        ms = csv_io.read_measurements_csv(path, ROBOT)
        return ("ok", ms.q.tobytes(), ms.positions.tobytes(),
                None if ms.rotations is None else ms.rotations.tobytes())
    except OptcalError as exc:
        return ("error", type(exc).__name__, str(exc))
    finally:
        monkeypatch.undo()


def test_random_numbers_are_parsed_as_python_floats(tmp_path):
    rng = np.random.default_rng(3)
    vals = rng.normal(0, 1, (500, 9)) * 10.0 ** rng.integers(-12, 12, (500, 9))
    path = tmp_path / "d.csv"
    path.write_text("a,b,c,d,e,f,g,h,i\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in vals)
                    + "\n")
    header, fast = read_numeric_table(path, "measurement file")
    assert header == _slow(path)[0]
    assert fast.tobytes() == _slow(path)[1].tobytes() == vals.tobytes()


@pytest.mark.parametrize("body", [
    "1,2\n\n3,4\n",          # blank line: loadtxt would skip it
    "1,2\n \n3,4\n",         # whitespace-only line
    "1,nan\n", "1,inf\n", "1,1e999\n", "1,0x10\n", "1,1_0\n", '1,"2"\n', "1,2,3\n", "1\n", "1,\n",
    "1,é\n", "1,2\n3,abc\n",
])
def test_fast_path_steps_aside(tmp_path, body):
    path = tmp_path / "d.csv"
    path.write_text("u,v\n" + body, encoding="utf-8")
    assert read_numeric_table(path, "measurement file") is None


def test_crlf_and_spaces_are_read(tmp_path):
    path = tmp_path / "d.csv"
    path.write_bytes(b"u, v\r\n 1 ,2\r\n3,\t4e-1\r\n")
    header, values = read_numeric_table(path, "measurement file")
    assert header == ["u", "v"] and values.tolist() == [[1.0, 2.0], [3.0, 0.4]]


CELLS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                  st.text(alphabet="0123456789+-.eE \t", max_size=6),
                  st.sampled_from(["", " ", "nan", "1e308", "1e-320", "9" * 400, "1,2", "+5", "1_0", "5."]))


@st.composite
def numeric_csv(draw):
    rows = [list(r) for r in ROWS]
    edits = st.tuples(st.integers(1, len(rows) - 1), st.integers(0, 20),
                      st.sampled_from(["cell", "drop_cell", "add_cell", "blank"]), CELLS)
    for r, c, op, cell in draw(st.lists(edits, max_size=3)):
        row = rows[r]
        if op == "blank" or not row:
            rows[r] = []
            continue
        c %= len(row)
        if op == "cell":
            row[c] = cell
        elif op == "drop_cell":
            del row[c]
        else:
            row.insert(c, cell)
    end = draw(st.sampled_from(["\n", "\r\n", ""]))
    return end.join(",".join(r) for r in rows) + draw(st.sampled_from([end, ""]))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(text=numeric_csv())
def test_fast_and_row_by_row_paths_agree(tmp_path, monkeypatch, text):
    path = tmp_path / "data.csv"
    path.write_bytes(text.encode("utf-8"))
    assert _outcome(path, monkeypatch, fast=True) == _outcome(path, monkeypatch, fast=False)


def test_fast_path_is_taken_for_plain_files(monkeypatch):
    calls = []
    monkeypatch.setattr(csv_io, "_parse", lambda *a: calls.append(a))
    ms = csv_io.read_measurements_csv(GOOD / "data.csv", ROBOT)
    assert not calls and ms.n_poses == len(ROWS) - 1
