"""kinematics_for is keyed on a robot's structure: robots that differ only in values the kinematic
vector ``p`` carries (the nominal robot and a calibrated one, one robot's sessions) share one
RobotKinematics, and its evaluation at each robot's own ``p`` is that robot's forward kinematics."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.kinematics.symbolic import structure_of
from optcal.kinematics.vectorized import fk
from optcal.model import Frame, load_robot
from optcal.model.joint_terms import with_joint_terms
from optcal.model.kinematic_params import kinematic_vector

from ..conftest import ROBOTS
from .test_joint_terms import UR10E


def _changed(robot, rng):
    """``robot`` with other joint values, limits and frames (as a calibration and a new session give)."""
    joints = []
    for j in robot.joints:
        if hasattr(j, "xyz"):
            j = dataclasses.replace(j, xyz=tuple(np.add(j.xyz, rng.normal(0, 1e-3, 3))), offset=j.offset + 1e-3,
                                    **{f: 1e-4 for f in ("scale", "compliance") if getattr(j, f) is not None})
        else:
            j = dataclasses.replace(j, d=j.d + 0.1, theta=j.theta + 1e-3)
        joints.append(dataclasses.replace(j, limits=(j.limits[0] - 0.01, j.limits[1] + 0.01)))
    return robot.replace(joints=tuple(joints), base=Frame((0.5, 0.2, 0.1), (0.0, 0.1, 0.2)),
                         tool=Frame((0.0, 0.0, 0.1), (0.0, 0.0, 0.0)))


@pytest.mark.parametrize("robot", [load_robot(ROBOTS / "zhang2022_6r.yaml"),
                                   with_joint_terms(load_robot(*UR10E), {"compliance", "scale"})],
                         ids=["dh", "urdf_with_terms"])
def test_robots_of_one_structure_share_kinematics(robot):
    other = _changed(robot, np.random.default_rng(1))
    assert other != robot and structure_of(other, True, True) == structure_of(robot, True, True)
    shared = kinematics_for(robot, base=True, tool=True)
    assert kinematics_for(other, base=True, tool=True) is shared
    Q = uniform_poses(robot, 5, seed=2)
    for r in (robot, other):
        np.testing.assert_allclose(shared.fk(Q, kinematic_vector(r)), fk(r, Q, kinematic_vector(r)), atol=1e-12)
    # a frame held fixed is built in: another base is other kinematics, each with its own base
    fixed = kinematics_for(other, base=False, tool=True)
    assert fixed is not kinematics_for(robot, base=False, tool=True)
    p = kinematic_vector(other)
    np.testing.assert_allclose(fixed.fk(Q, p), fk(other, Q, p), atol=1e-12)
