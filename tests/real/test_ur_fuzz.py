"""Fuzzing UR calibration files (issue 12): random line and value mutations of a valid
calibration.conf never give anything but an import whose deltas are finite and bounded, or a
one-line DataError naming the file."""
from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from optcal.data.ur_calibration import apply_ur_calibration
from optcal.data.ur_calibration_file import MAX_DELTA, read_ur_calibration
from optcal.model import load_robot

from ..conftest import FUZZ_SETTINGS, REPO, load_or_one_line_error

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


def _import(path):
    cal = read_ur_calibration(path)
    return cal, apply_ur_calibration(NOMINAL, cal)


@settings(max_examples=150, **FUZZ_SETTINGS)
@given(text=mutated())
def test_mutated_ur_calibration_files(tmp_path_factory, text):
    imported = load_or_one_line_error(tmp_path_factory, "calibration.conf", text, _import)
    if imported is not None:  # finite, bounded deltas and a model of the nominal's joints
        cal, raw = imported
        deltas = [v for key in ("delta_theta", "delta_a", "delta_d", "delta_alpha") for v in getattr(cal, key)]
        assert all(math.isfinite(v) and abs(v) <= MAX_DELTA for v in deltas)
        assert raw.n_joints == NOMINAL.n_joints
