"""Fuzzing UR calibration files (issue 12): random line and value mutations of a valid
calibration.conf never give anything but an import whose deltas are finite and bounded, or a
one-line DataError naming the file."""
from __future__ import annotations

import math
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from optcal.data.ur_calibration import MAX_DELTA, apply_ur_calibration, read_ur_calibration
from optcal.errors import OptcalError
from optcal.model import load_robot

REPO = Path(__file__).resolve().parents[2]
GOOD = (REPO / "tests" / "bad_inputs" / "good" / "ur.conf").read_text().splitlines()
NOMINAL = load_robot(REPO / "yaml_robots" / "ur10e.yaml")
TOKENS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.text(max_size=6),
                   st.sampled_from(["", "[", "]", ",", "=", "nan", "1e400", "-0", "[mounting]", "[other]",
                                    "delta_d = [1, 2]", "calibration_status = x", "9" * 400, "1e5", "é"]))


@st.composite
def mutated(draw):
    lines = list(GOOD)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["token", "drop", "dup", "insert", "truncate"]))
        k = draw(st.integers(0, len(lines) - 1)) if lines else 0
        if op == "token" and lines:
            line = lines[k]
            c = draw(st.integers(0, len(line)))
            cut = draw(st.integers(0, 8))
            lines[k] = line[:c] + draw(TOKENS) + line[c + cut:]
        elif op == "drop" and lines:
            lines.pop(k)
        elif op == "dup" and lines:
            lines.insert(k, lines[k])
        elif op == "insert":
            lines.insert(k, draw(TOKENS))
        elif op == "truncate" and lines:
            lines = lines[:k + 1]
            lines[-1] = lines[-1][:draw(st.integers(0, len(lines[-1])))]
    return "\n".join(lines) + "\n"


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=mutated())
def test_mutated_ur_calibration_files(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("urfuzz") / "calibration.conf"
    path.write_text(text, encoding="utf-8")
    try:
        cal = read_ur_calibration(path)
        raw = apply_ur_calibration(NOMINAL, cal)
    except OptcalError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and "calibration.conf" in msg, msg
        return
    for key in ("delta_theta", "delta_a", "delta_d", "delta_alpha"):
        assert all(math.isfinite(v) and abs(v) <= MAX_DELTA for v in getattr(cal, key))
    assert raw.n_joints == NOMINAL.n_joints
