"""The one YAML loader (optcal.io_yaml) and the one reader (optcal.io_read), issue 12."""
from __future__ import annotations

import math
import os
import threading

import pytest

from optcal.data import load_mapping
from optcal.errors import MAX_MESSAGE, DataError, ModelError, OptcalError, ProblemError
from optcal.io_read import read_bytes
from optcal.io_yaml import MAX_BYTES, load_yaml_text
from optcal.model import load_robot
from optcal.study import load_problem

from ..conftest import GOOD



def _load(text):
    return load_yaml_text(text, "problem file", "p.yaml")


@pytest.mark.parametrize("text,value", [
    ("x: 1e-3", 0.001), ("x: 1.5E+2", 150.0), ("x: .5", 0.5), ("x: -7", -7), ("x: 0o17", 15),
    ("x: 0x1F", 31), ("x: 0", 0), ("x: yes", "yes"), ("x: off", "off"), ("x: 2001-12-14", "2001-12-14"),
    ("x: true", True), ("x: False", False), ("x: ~", None), ("x: null", None), ("x:", None),
    ("x: '0615'", "0615"), ("x: '-1:30'", "-1:30"), ("x: 0:30", "0:30"), ("x: 12e", "12e"),
])
def test_yaml_1_2_scalars(text, value):
    assert _load(text) == {"x": value}


def test_infinities_are_floats_for_the_validators():
    assert math.isinf(_load("x: -.inf")["x"]) and math.isnan(_load("x: .nan")["x"])


@pytest.mark.parametrize("text,fragment", [
    ("a:\n  b: [1, 0615]", "line 2, field 'a.b[2]': '0615' is a YAML 1.1 octal number (397)"),
    ("t: -1:30", "field 't': '-1:30' is a YAML 1.1 sexagesimal number (-90)"),
    ("t: 1:30.5", "is a YAML 1.1 sexagesimal number (90.5)"),
    ("n: 1_000", "is a YAML 1.1 number with '_'"),
    ("n: 0b101", "is a YAML 1.1 binary number"),
    ("n: !!int '0615'", "malformed YAML (ValueError"),
    ("{[1, 2]: x}", "key 'a sequence' is not a string"),
    ("a: 1\nb: 2\na: 3", "line 3: malformed YAML (duplicated key 'a')"),
    ("a: &x {k: 1}\nb: {<<: *x, <<: *x}", "duplicated key '<<'"),
    ("a: {<<: 3}", "merge key '<<' needs a mapping"),
    ("a: !!python/object:os.system x", "could not determine a constructor"),
    ("a: [1, 2", "malformed YAML"),
])
def test_refused_documents_name_the_line_and_field(text, fragment):
    with pytest.raises(ProblemError) as exc:
        _load(text)
    assert fragment in str(exc.value) and str(exc.value).startswith("problem file 'p.yaml'")


def test_merge_keys_are_supported_and_own_keys_win(tmp_path):
    plain = load_robot(GOOD / "robot.yaml")
    lines = (GOOD / "robot.yaml").read_text().splitlines()
    joint1 = lines[4].split("- ", 1)[1]
    text = "\n".join(lines[:4] + [f"  - &j1 {joint1}", "  - {<<: *j1, d: 0, theta: -90, a: 705, alpha: 0, "
                                                       "limits: [-100, 110]}"] + lines[6:]) + "\n"
    path = tmp_path / "merged.yaml"
    path.write_text(text)
    assert load_robot(path) == plain


def test_alias_bomb_fails_fast_with_a_short_message():
    import time

    text = "a: &a [" + ", ".join(["x"] * 10) + "]\n"
    for i in range(1, 12):
        text += f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}" if i > 1 else "*a"] * 10) + "]\n"
    t0 = time.perf_counter()
    with pytest.raises(ProblemError, match="aliases expand to more than 100000 values") as exc:
        _load(text)
    assert time.perf_counter() - t0 < 5 and len(str(exc.value)) < 200


def test_shared_aliases_within_the_limit_load():
    doc = _load("base: &b {distribution: uniform, half_width: 0.1}\nnoise: {joint: *b, measurement: *b}")
    assert doc["noise"]["joint"] == doc["noise"]["measurement"] == doc["base"]


def test_nesting_is_limited_without_recursion_error():
    with pytest.raises(ProblemError, match="nested deeper than 64 levels"):
        _load("x: " + "[" * 100_000 + "]" * 100_000)
    assert _load("x: " + "[" * 60 + "]" * 60) is not None


def test_every_file_kind_uses_the_loader(tmp_path):
    robot = tmp_path / "robot.yaml"
    robot.write_text((GOOD / "robot.yaml").read_text().replace("d: 85,", "d: 085,"))
    with pytest.raises(ModelError, match=r"robot file .* field 'joints\[6\].d': '085' is a YAML 1.1 octal"):
        load_robot(robot)
    mapping = tmp_path / "mapping.yaml"
    mapping.write_text("joints: [q1, q2, q3, q4, q5, q6]\nposition: [x, y, z]\nlength_unit: mm\njoint_unit: 0:30\n"
                       "joint_unit: deg\n")
    with pytest.raises(DataError, match=r"column mapping file .*duplicated key 'joint_unit'"):
        load_mapping(mapping)
    problem = tmp_path / "problem.yaml"
    problem.write_text((GOOD / "problem.yaml").read_text().replace("iterations: 10", "iterations: 1_0"))
    with pytest.raises(ProblemError, match=r"field 'iterations': '1_0' is a YAML 1.1 number"):
        load_problem(problem)


def test_size_limit(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_bytes(b"# padding\n" * (MAX_BYTES // 10 + 1))
    with pytest.raises(ModelError, match="is larger than the 4 MiB limit of a robot file"):
        load_robot(big)
    with pytest.raises(DataError, match="100 bytes is larger than the 10 bytes limit"):
        read_bytes(_write(tmp_path / "x.csv", b"1" * 100), "measurement file", limit=10)


def _write(path, data):
    path.write_bytes(data)
    return path


def test_fifo_and_devices_are_refused_without_blocking(tmp_path):
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    result = {}

    def load():
        try:
            load_robot(fifo)
        except ModelError as exc:
            result["error"] = str(exc)

    worker = threading.Thread(target=load, daemon=True)
    worker.start()
    worker.join(10)
    assert not worker.is_alive(), "reading a FIFO blocked"
    assert "not a regular file" in result["error"]
    for dev in ("/dev/zero", "/dev/null"):
        with pytest.raises(DataError, match="not a regular file"):
            read_bytes(dev, "measurement file")


def test_long_messages_are_shortened():
    exc = OptcalError("x" * 10 * MAX_MESSAGE)
    assert len(str(exc)) <= MAX_MESSAGE and str(exc).endswith("characters, shortened)")


def test_reach_limit_of_robot_files(tmp_path):
    text = (GOOD / "robot.yaml").read_text()
    gantry = tmp_path / "gantry.yaml"  # 2.3 m in a metre file: fine; 2295 m: mm values
    gantry.write_text(text.replace("length: mm", "length: m").replace("d: 615,", "d: 0.615,")
                      .replace("a: 705,", "a: 0.705,").replace("a: 135,", "a: 0.135,").replace("d: 755,", "d: 0.755,")
                      .replace("d: 85,", "d: 0.085,"))
    assert load_robot(gantry).length_unit == "m"
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(text.replace("length: mm", "length: m"))
    with pytest.raises(ModelError, match="add up to 2295 m, more than 100 m; are the values in mm"):
        load_robot(wrong)


def test_urdf_entity_bomb_is_refused():
    """URDF is XML: any DOCTYPE / ENTITY declaration is refused before expansion, one line, at once."""
    from optcal.model.urdf_chain import parse_urdf_chain

    entities = "".join(f'<!ENTITY e{i + 1} "{f"&e{i};" * 10}">' for i in range(9))
    text = f'<?xml version="1.0"?><!DOCTYPE r [<!ENTITY e0 "lol">{entities}]><robot name="&e9;"></robot>'
    with pytest.raises(DataError, match=r"URDF file 'bomb.urdf', line 1: a DOCTYPE or ENTITY declaration is not allowed"):
        parse_urdf_chain(text, "bomb.urdf", "base_link", "tool0")


def test_libyaml_events_read_as_the_python_parser():
    """The loader takes its events from libyaml when PyYAML has it: every catalog robot and
    problem file, and the scalar forms above, read the same as with PyYAML's Python parser."""
    import glob

    import yaml

    from optcal import io_yaml

    class PythonLoader(io_yaml._Composer, yaml.SafeLoader):
        yaml_implicit_resolvers = io_yaml._Loader.yaml_implicit_resolvers
        yaml_constructors = io_yaml._Loader.yaml_constructors

    root = os.path.join(os.path.dirname(__file__), "..", "..")
    paths = sorted(glob.glob(os.path.join(root, "yaml_robots", "*.yaml")) +
                   glob.glob(os.path.join(root, "problems", "*.yaml")))
    assert len(paths) > 5 and (io_yaml._Parser is not None) == yaml.__with_libyaml__
    texts = [open(p, encoding="utf-8").read() for p in paths]
    texts += ["x: [1e-3, .5, 0o17, 0x1F, yes, 2001-12-14, ~, '0615', 0:30, 12e, .inf]",
              "a: &x {k: 1}\nb: {<<: *x, j: 2}", "s: 'it''s'\nt: \"\\u00e9\"\nu: |\n  two\n  lines\n"]
    for text in texts:
        want = yaml.load(text, Loader=PythonLoader)
        got = _load(text)
        assert got == want and repr(got) == repr(want)


def test_the_seeded_non_printable_pattern_matches_pyyamls_on_every_code_point():
    """The start-up seed of optcal.io_yaml (a cheap spelling of PyYAML's NON_PRINTABLE class) matches
    exactly the characters PyYAML's own pattern does, and is the one PyYAML's reader uses."""
    import re
    import subprocess
    import sys

    from optcal.io_yaml import NON_PRINTABLE, PYYAML_NON_PRINTABLE

    text = "".join(map(chr, range(0x110000)))
    theirs = re.compile(PYYAML_NON_PRINTABLE, re.UNICODE)  # another cache key: compiled from PyYAML's text
    assert theirs.pattern == PYYAML_NON_PRINTABLE
    ours = [m.start() for m in re.compile(NON_PRINTABLE).finditer(text)]
    assert ours == [m.start() for m in theirs.finditer(text)] and len(ours) > 2000
    code = ("import optcal.io_yaml, yaml, sys; "
            "sys.exit(yaml.reader.Reader.NON_PRINTABLE.pattern != optcal.io_yaml.NON_PRINTABLE)")
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0  # PyYAML's pattern unchanged
