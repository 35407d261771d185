"""Fuzzing measurement CSVs (issue 7 item 2): random mutations of a valid file never give
anything but a valid MeasurementSet (finite, within limits) or a one-line OptcalError."""
from __future__ import annotations


import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from optcal.data import read_measurements_csv
from optcal.errors import OptcalError
from optcal.model import load_robot

from ..conftest import GOOD

HERE = GOOD
ROBOT = load_robot(HERE / "robot.yaml")
ROWS = [line.split(",") for line in (HERE / "data.csv").read_text().strip().splitlines()]
CELLS = st.one_of(st.text(max_size=6), st.floats(allow_nan=True, allow_infinity=True).map(repr),
                  st.sampled_from(["", " ", "nan", "inf", "-inf", "1e308", "1e-320", "9" * 400, "é", "1,2",
                                   '"', "0x10", "1_000", "+5", "—3"]))


@st.composite
def mutated_csv(draw):
    rows = [list(r) for r in ROWS]
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["cell", "drop_cell", "add_cell", "drop_row", "dup_row", "header", "swap"]))
        r = draw(st.integers(0, len(rows) - 1))
        if not rows[r]:
            continue
        c = draw(st.integers(0, len(rows[r]) - 1))
        if op == "cell":
            rows[r][c] = draw(CELLS)
        elif op == "drop_cell":
            rows[r].pop(c)
        elif op == "add_cell":
            rows[r].insert(c, draw(CELLS))
        elif op == "drop_row" and len(rows) > 1:
            rows.pop(r)
        elif op == "dup_row":
            rows.insert(r, list(rows[r]))
        elif op == "header":
            rows[0][c % len(rows[0])] = draw(st.sampled_from(["q1", "x", "qq", "", "Z", "q7", "rx"]))
        elif op == "swap":
            c2 = draw(st.integers(0, len(rows[r]) - 1))
            for row in rows:
                if c < len(row) and c2 < len(row):
                    row[c], row[c2] = row[c2], row[c]
    return "\n".join(",".join(r) for r in rows) + "\n"


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=mutated_csv())
def test_mutated_measurement_files(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("csvfuzz") / "data.csv"
    path.write_text(text, encoding="utf-8")
    try:
        ms = read_measurements_csv(path, ROBOT)
    except OptcalError as exc:
        assert str(exc) and "\n" not in str(exc) and "data.csv" in str(exc)
        return
    assert np.all(np.isfinite(ms.q)) and np.all(np.isfinite(ms.positions))
    lim = ROBOT.joint_limits()
    assert np.all(ms.q >= lim[:, 0] - 1e-12) and np.all(ms.q <= lim[:, 1] + 1e-12)
    assert len(ms.q) == len(ms.positions) >= 1
