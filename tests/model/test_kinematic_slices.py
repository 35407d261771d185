"""The kinematic vector's one decoder (:func:`optcal.model.layout.kinematic_slices`): joint blocks
| base 6 | tool 6, for DH, MDH (beta) and joint-origin (URDF) robots."""
from __future__ import annotations

import numpy as np
import pytest

from optcal.model import kinematic_vector, load_robot
from optcal.model.layout import BASE_NAMES, TOOL_NAMES, kinematic_names, kinematic_slices, robot_from_kinematic
from optcal.model.urdf_robot import to_joint_origin

from ..conftest import ROBOTS


def _robots():
    dh = load_robot(ROBOTS / "zhang2022_6r.yaml")
    return [dh, load_robot(ROBOTS / "puma560.yaml"), to_joint_origin(dh)]


@pytest.mark.parametrize("robot", _robots(), ids=lambda r: f"{r.name}-{r.convention}")
def test_slices_cover_the_vector_in_order_and_name_its_parts(robot):
    s = kinematic_slices(robot)
    names = np.array(kinematic_names(robot))
    assert s.n == len(kinematic_vector(robot)) == len(names)
    assert tuple(names[s.base]) == BASE_NAMES and tuple(names[s.tool]) == TOOL_NAMES
    starts = [b.start for b in s.joints] + [s.base.start]
    assert starts[0] == 0 and all(b.stop == nxt for b, nxt in zip(s.joints, starts[1:]))
    for i, (joint, block) in enumerate(zip(robot.joints, s.joints), start=1):
        assert list(names[block]) == [joint.parameter_name(f, i) for f in joint.field_names()]
    assert s.chain == slice(0, s.base.start) and s.frames == slice(s.base.start, s.n)


@pytest.mark.parametrize("robot", _robots(), ids=lambda r: f"{r.name}-{r.convention}")
def test_split_and_robot_from_kinematic_round_trip(robot):
    p = kinematic_vector(robot) + np.linspace(1e-3, 2e-3, kinematic_slices(robot).n)
    blocks, base, tool = kinematic_slices(robot).split(p)
    assert np.array_equal(np.concatenate([v for _, v in blocks] + [base, tool]), p)
    again = robot_from_kinematic(robot, p, base=True, tool=True)
    assert np.allclose(kinematic_vector(again), p, rtol=0, atol=1e-15)
