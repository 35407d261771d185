"""Per-pose kernels without pose-independent work (optcal.kinematics.hoist), checked against the
Functions they replace on every catalog robot (DH, MDH, prismatic joints) and a URDF robot with
skewed axes, position and pose data, residual and Jacobian."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from optcal.kinematics import kinematics_for
from optcal.kinematics.hoist import hoisted, joint_features
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout, load_robot
from optcal.problem.backends import hoisted_pose_function, pose_residual_function

from ..conftest import ROBOTS
from .test_joint_origin_jacobian import TIAGO, _tilted

CATALOG = sorted(p.name for p in ROBOTS.glob("*.yaml"))


def _robot(name):
    if name == "tiago-skewed":
        return _tilted(load_robot(TIAGO, "base_footprint:gripper_tool_link"))
    return load_robot(ROBOTS / name)


def _pose_functions(robot, measure, jacobian):
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    kin = kinematics_for(layout)
    key = (robot, kin.base, kin.tool, measure, tuple(layout.columns))
    return (pose_residual_function(*key, jacobian, transposed=jacobian),
            hoisted_pose_function(*key, jacobian), layout)


def _ops(fun):
    return {fun.instruction_id(k) for k in range(fun.n_instructions())}


@pytest.mark.parametrize("name", CATALOG + ["tiago-skewed"])
@pytest.mark.parametrize("measure", ["position", "pose"])
def test_hoisted_kernel_equals_the_original(name, measure):
    if name == "tiago-skewed" and not TIAGO.exists():
        pytest.skip("the TIAGo URDF is not present")
    robot = _robot(name)
    for jacobian in (True, False):
        f, h, layout = _pose_functions(robot, measure, jacobian)
        assert h is not None, f"{name}: the kernel was not rewritten"
        rng = np.random.default_rng(3)
        Q = uniform_poses(robot, 40, 5)
        x = rng.normal(0, 1e-2, layout.n)
        w = np.asarray(h.pre(x)).ravel()
        qcs = joint_features(Q)
        ydim = f.nnz_in(2)
        for i in range(len(Q)):
            y = rng.normal(0, 1.0, ydim)
            want = f(x, Q[i], y)
            got = h.g(w, qcs[i], y)
            want, got = ([want], [got]) if f.n_out() == 1 else (want, got)
            for a, b in zip(want, got):
                a, b = np.asarray(a), np.asarray(b)
                assert a.shape == b.shape
                assert np.abs(a - b).max() <= 1e-12 * (1.0 + np.abs(a).max())


@pytest.mark.parametrize("name", ["zhang2022_6r.yaml", "puma560.yaml", "franka_panda.yaml"])
def test_revolute_kernels_compute_no_trigonometric_function_per_pose(name):
    """The per-pose kernel of an all-revolute robot has no sin/cos left (they are in pre(x), on
    the shared input, and in cos q / sin q, computed once per data set); the original had them."""
    robot = _robot(name)
    assert all(j.is_revolute for j in robot.joints)
    f, h, _ = _pose_functions(robot, "pose", True)
    trig = {ca.OP_SIN, ca.OP_COS}
    assert trig & _ops(f)
    assert not trig & _ops(h.g)
    assert trig & _ops(h.pre)


def test_a_function_the_rewrite_cannot_take_is_left_as_it_is():
    x, q, y = ca.MX.sym("x", 2), ca.MX.sym("q", 2), ca.MX.sym("y", 1)
    mx = ca.Function("mx", [x, q, y], [ca.cos(x[0] + q[1]) * y])
    assert hoisted(mx) is None  # not an SX Function
    xs, qs, ys = ca.SX.sym("x", 2), ca.SX.sym("q", 2), ca.SX.sym("y", 1)
    two_in = ca.Function("two", [xs, qs], [ca.cos(xs[0] + qs[1])])
    assert hoisted(two_in) is None  # not of (x, q, y)


def test_angle_forms_are_expanded_in_either_order_and_for_bare_joint_values():
    x, q, y = ca.SX.sym("x", 2), ca.SX.sym("q", 2), ca.SX.sym("y", 1)
    e = ca.vertcat(ca.cos(x[0] + q[1]), ca.sin(q[0] + x[1]), ca.cos(q[0]) * y, ca.sin(2 * q[1]), x[0] * x[1])
    f = ca.Function("f", [x, q, y], [e])
    h = hoisted(f)
    assert h is not None
    # sin(2 q) is not an angle form: it stays a per-pose sin; the rest are expanded
    assert sum(h.g.instruction_id(k) in (ca.OP_SIN, ca.OP_COS) for k in range(h.g.n_instructions())) == 1
    rng = np.random.default_rng(1)
    for _ in range(20):
        xv, qv, yv = rng.normal(0, 2, 2), rng.uniform(-4, 4, 2), rng.normal(0, 1, 1)
        want = np.asarray(f(xv, qv, yv)).ravel()
        got = np.asarray(h.g(h.pre(xv), joint_features(qv[None, :]).ravel(), yv)).ravel()
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)
