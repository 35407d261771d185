"""Robot files: strict validation with one-line messages, exact round trip, layout bookkeeping."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import yaml

from optcal.cli import main
from optcal.errors import ModelError, OptcalWarning
from optcal.model import ParameterLayout, dump_robot, load_robot, save_robot

from ..conftest import REPO, ROBOTS, robot_files

GOOD = """name: t
convention: dh
units: {length: mm, angle: deg}
joints:
  - {type: revolute, d: 615, theta: 0, a: 0, alpha: -90, limits: [-180, 180]}
  - {type: revolute, d: 0, theta: -90, a: 705, alpha: 0, limits: [-100, 110]}
"""

# (name, text replacing GOOD, expected message fragment)
BAD = [
    ("malformed", "name: t\njoints: [\n", "malformed YAML"),
    ("not_mapping", "- 1\n- 2\n", "expected a mapping at the top level"),
    ("unknown_top", GOOD + "colour: red\n", "field 'colour': unknown key (allowed: name, convention, units, joints, base, tool)"),
    ("missing_units", GOOD.replace("units: {length: mm, angle: deg}\n", ""), "field 'units': missing"),
    ("missing_angle_unit", GOOD.replace(", angle: deg", ""), "field 'units.angle': missing"),
    ("bad_unit", GOOD.replace("length: mm", "length: inch"), "field 'units.length': expected one of mm, m, got 'inch'"),
    ("bad_convention", GOOD.replace("convention: dh", "convention: dhx"), "field 'convention': expected one of dh, mdh, urdf"),
    ("zero_joints", GOOD.split("joints:")[0] + "joints: []\n", "field 'joints': expected a non-empty list of joints, got []"),
    ("non_numeric", GOOD.replace("alpha: 0,", "alpha: abc,"), "joint 2, field 'alpha': expected a finite number, got 'abc'"),
    ("nan", GOOD.replace("d: 615", "d: .nan"), "joint 1, field 'd': expected a finite number, got nan"),
    ("inf", GOOD.replace("a: 705", "a: .inf"), "joint 2, field 'a': expected a finite number, got inf"),
    ("bool", GOOD.replace("d: 615", "d: true"), "joint 1, field 'd': expected a finite number, got True"),
    ("inverted_limits", GOOD.replace("[-100, 110]", "[110, -100]"), "joint 2, field 'limits': lower limit 110 is above upper limit -100"),
    ("limits_shape", GOOD.replace("[-100, 110]", "[-100]"), "joint 2, field 'limits': expected [lo, hi]"),
    ("missing_limits", GOOD.replace(", limits: [-100, 110]", ""), "joint 2, field 'limits': missing"),
    ("unknown_joint_key", GOOD.replace("alpha: 0,", "alpha: 0, gamma: 1,"), "joint 2, field 'gamma': unknown key (allowed:"),
    ("bad_type", GOOD.replace("type: revolute, d: 0", "type: spherical, d: 0"), "joint 2, field 'type': expected one of revolute, prismatic"),
    ("missing_field", GOOD.replace("theta: -90, ", ""), "joint 2, field 'theta': missing"),
    ("duplicate_key", GOOD + "name: u\n", "duplicated key 'name'"),
    ("bad_frame", GOOD + "tool: {xyz: [0, 0], rpy: [0, 0, 0]}\n", "field 'tool.xyz': expected a list of 3 numbers"),
    ("python_tag", GOOD.replace("name: t", "name: !!python/object/apply:os.system ['true']"), "malformed YAML"),
]


@pytest.mark.parametrize("name,text,fragment", BAD, ids=[b[0] for b in BAD])
def test_bad_robot_file(tmp_path, capsys, name, text, fragment):
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    with pytest.raises(ModelError) as err:
        load_robot(path)
    message = str(err.value)
    assert fragment in message
    assert str(path) in message and "\n" not in message
    assert main(["info", str(path)]) == 2
    stderr = capsys.readouterr().err
    assert fragment in stderr and "Traceback" not in stderr and len(stderr.strip().splitlines()) == 1


def test_missing_file(tmp_path):
    with pytest.raises(ModelError, match="file not found"):
        load_robot(tmp_path / "nope.yaml")


def test_rad_file_with_degree_values_warns(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text(GOOD.replace("angle: deg", "angle: rad"))
    with pytest.warns(OptcalWarning, match=r"joint 1, field 'alpha'.*> 2\*pi"):
        load_robot(path)


def test_degree_file_does_not_warn(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text(GOOD)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_robot(path)


@pytest.mark.parametrize("path", robot_files(), ids=lambda p: p.stem)
def test_round_trip_exact(tmp_path, path):
    robot = load_robot(path)
    out = tmp_path / "copy.yaml"
    save_robot(robot, out, header="round trip")
    again = load_robot(out)
    assert again == robot
    # and with perturbed values (calibrated robots carry arbitrary floats)
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    dp = np.random.default_rng(0).normal(0, 1e-3, layout.n)
    calibrated = layout.apply(dp)
    save_robot(calibrated, out)
    first = load_robot(out)  # a degree file holds the nearest decimal: equal to ~1 ulp
    for a, b in zip(_kin(first), _kin(calibrated)):
        assert a == pytest.approx(b, rel=1e-15, abs=1e-15)
    save_robot(first, out)
    assert load_robot(out) == first  # load -> save -> load is exact


def _kin(robot):
    from optcal.model import kinematic_vector

    return kinematic_vector(robot)


def test_units_are_converted(tmp_path):
    robot = load_robot(ROBOTS / "zhang2022_6r.yaml")
    assert robot.joints[0].alpha == pytest.approx(-math.pi / 2)
    assert robot.joints[1].limits == pytest.approx((-100 * math.pi / 180, 110 * math.pi / 180))
    doc = yaml.safe_load(dump_robot(robot))
    assert doc["joints"][1]["theta"] == pytest.approx(-90)


def test_layout_names_and_units(paper_robot):
    layout = ParameterLayout.for_robot(paper_robot, base=True, tool=True)
    assert layout.names[:5] == ("d1", "theta1", "a1", "alpha1", "d2")
    assert layout.names[-12:-6] == ("base_x", "base_y", "base_z", "base_roll", "base_pitch", "base_yaw")
    assert layout.n == 36
    assert layout.unit_of("theta3") == "deg" and layout.unit_of("a2") == "mm"
    dp = np.zeros(layout.n)
    dp[layout.index("theta3")] = math.radians(0.11)
    assert layout.by_name(dp)["theta3"] == pytest.approx(0.11)
    sub = layout.subset(["a5", "d3"])
    assert sub.names == ("d3", "a5")
    P = layout.embedding(sub)
    assert P.shape == (36, 2) and P[layout.index("a5"), 1] == 1.0
    with pytest.raises(ModelError, match="unknown parameter 'zz'"):
        layout.subset(["zz"])


def test_cli_info_json(capsys):
    assert main(["info", str(ROBOTS / "zhang2022_6r.yaml"), "--json"]) == 0
    import json

    info = json.loads(capsys.readouterr().out)
    assert info["n_parameters"] == 24 and info["robot"] == "zhang2022-6r"
    # at q = 0 the paper robot's tool point (eq. 4 product) lies in the x-z plane
    assert abs(info["fk"]["zero"]["xyz"][1]) < 1e-9


def test_robot_files_are_written_as_pyyamls_own_emitter_writes_them():
    """dump_robot uses libyaml's emitter when PyYAML has it; the text is the Python emitter's,
    for every catalog robot, a URDF chain and names that need quoting or escapes."""
    from optcal.model import robot_file

    class PythonEmitter(yaml.SafeDumper):
        pass

    for kind, fn in ((list, robot_file._represent_list), (str, robot_file._represent_str),
                     (float, robot_file._represent_float)):
        PythonEmitter.add_representer(kind, fn)
    paper = load_robot(ROBOTS / "zhang2022_6r.yaml")
    robots = [load_robot(p) for p in sorted(ROBOTS.glob("*.yaml"))]
    robots += [load_robot(REPO / "tests" / "bad_inputs" / "good" / "two_joint.urdf")]
    robots += [paper.replace(name=n) for n in ("ü 'x' #1: a", "x" * 150, "1e3", "yes", "a\tb", "", "🤖", " lead")]
    for robot in robots:
        doc = robot_file.robot_to_dict(robot)
        want = yaml.dump(doc, Dumper=PythonEmitter, sort_keys=False, width=100)
        assert robot_file.dump_robot(robot) == want, robot.name
