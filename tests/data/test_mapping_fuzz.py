"""Fuzzing column mapping files (issue 12): random mutations of a valid mapping never give
anything but a valid MeasurementSet read through it or a one-line OptcalError naming a file."""
from __future__ import annotations

import copy

import numpy as np
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from optcal.data import load_mapping, read_measurements_csv
from optcal.errors import OptcalError
from optcal.model import load_robot

from ..conftest import FUZZ_SETTINGS, GOOD, load_or_one_line_error
from ..model.test_robot_fuzz import _mutate, _paths

HERE = GOOD
ROBOT = load_robot(HERE / "robot.yaml")
MAPPING = {"joints": ["q1", "q2", "q3", "q4", "q5", "q6"], "position": ["x", "y", "z"],
           "length_unit": "mm", "joint_unit": "deg"}
COLUMNS = ["q1", "q2", "q3", "q4", "q5", "q6", "x", "y", "z"]
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True),
                   st.sampled_from(COLUMNS + ["m", "mm", "deg", "rad", "rpy", "rotvec", "quaternion", "", "é"]),
                   st.lists(st.sampled_from(COLUMNS + ["qq", ""]), max_size=7),
                   st.dictionaries(st.sampled_from(["joints", "position", "mapping"]), st.integers(), max_size=2))
TEXT_EDITS = st.sampled_from(["", "&a ", "*a", "<<: {}", "0615", "-1:30", "!!python/none", "[", "{", "'",
                              "\t", "1_0", "9" * 40, ": :", "\x00"])


@st.composite
def mutated(draw):
    doc = copy.deepcopy(MAPPING)
    if draw(st.booleans()):
        doc = {"mapping": doc}
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(list(_paths(doc))))
        doc = _mutate(doc, path, draw(st.sampled_from(["delete", "replace", "insert"])), draw(VALUES))
    text = yaml.safe_dump(doc, allow_unicode=True)
    if draw(st.booleans()):  # raw text edits: YAML-level hostility
        k = draw(st.integers(0, len(text)))
        text = text[:k] + draw(TEXT_EDITS) + text[k:]
    return text


def _read(path):
    mapping = load_mapping(path)
    try:
        return mapping, read_measurements_csv(HERE / "data.csv", ROBOT, mapping)
    except OptcalError as exc:  # a valid mapping the data do not fit: blamed on data or mapping
        assert "data.csv" in str(exc) or "mapping.yaml" in str(exc), str(exc)
        return None


@settings(max_examples=120, **FUZZ_SETTINGS)
@given(text=mutated())
def test_mutated_mapping_files(tmp_path_factory, text):
    out = load_or_one_line_error(tmp_path_factory, "mapping.yaml", text, _read)
    if out is None:
        return
    mapping, ms = out
    cols = mapping.columns()
    assert len(set(cols)) == len(cols)  # one column, one quantity
    assert np.all(np.isfinite(ms.q)) and np.all(np.isfinite(ms.positions))
