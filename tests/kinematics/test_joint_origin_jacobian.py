"""Joint-origin model: CasADi AD vs the numpy closed form vs central finite differences."""
from __future__ import annotations

import numpy as np
import pytest

from optcal.kinematics import kinematics_for
from optcal.kinematics.finite_diff import fd_pose_jacobian
from optcal.kinematics.sampling import uniform_poses
from optcal.kinematics.vectorized import fk_and_jacobian
from optcal.model import ParameterLayout, load_robot

from ..conftest import SHARED_REAL

TIAGO = SHARED_REAL / "tiago_mocap" / "tiago_48_schunk.urdf"


def _tilted(robot):
    """TIAGo with skewed joint axes (any direction) and non-zero offsets: no special structure."""
    rng = np.random.default_rng(7)
    joints = []
    for j in robot.joints:
        axis = np.asarray(j.axis) + rng.normal(0, 0.3, 3)
        joints.append(j.__class__(**{**j.__dict__, "axis": tuple(axis / np.linalg.norm(axis)),
                                     "offset": float(rng.normal(0, 0.1))}))
    return robot.replace(joints=tuple(joints))


@pytest.mark.parametrize("tilt", [False, True], ids=["urdf-axes", "skewed-axes"])
def test_ad_vs_closed_form_vs_finite_differences(tilt):
    robot = load_robot(TIAGO, "base_footprint:gripper_tool_link")
    robot = _tilted(robot) if tilt else robot
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    Q = uniform_poses(robot, 12, 1)
    p = layout.expand(np.random.default_rng(2).normal(0, 1e-2, layout.n))
    kin = kinematics_for(layout)
    J_ad = kin.pose_jacobian(Q, p)[:, :, list(layout.columns)]
    T_np, J_np = fk_and_jacobian(robot, Q, p, columns=layout.columns)
    J_fd = fd_pose_jacobian(robot, Q, p, layout.columns, np.full(layout.n, 1e-6))
    assert np.abs(kin.fk(Q, p) - T_np).max() < 1e-12
    assert np.abs(J_ad - J_np).max() < 1e-11
    assert np.abs(J_ad - J_fd).max() < 1e-7
    # and the identification Jacobian the problems use is those columns
    J_id = kin.identification_jacobian(Q, layout, "pose", p[list(layout.columns)] - layout.nominal)
    assert np.abs(J_id - J_ad.reshape(-1, layout.n)).max() < 1e-12
