"""CasADi forward kinematics and identification Jacobians, built once per robot.

``RobotKinematics(robot)`` builds named CasADi Functions of the joint values ``q`` (shape
``(n_joints,)``, radians / length unit) and the kinematic vector ``p`` (shape ``(n_kin,)``,
see :mod:`optcal.model.layout`):

* ``T_base_tool(q, p) -> (4, 4)``: ``Base * A_1 ... A_N * Tool`` (paper eq. 5, docs/spec.md section 1);
* ``J_pose(q, p) -> (6, n_kin)``: rows 0-2 the derivative of the tool position in the base
  (measurement) frame; rows 3-5 the small-rotation vector ``delta`` of the tool frame
  **expressed in the tool (end) frame**, ``R(p + dp) = R(p) exp([delta]x)``, as in paper
  eq. 12-17. Both from CasADi AD;
* ``residual(q, p, y) -> r`` and ``residual_jac(q, p, y) -> (r, dr/dp)`` for the
  identification problem: position rows ``pos(q, p) - y[0:3]`` and, for pose data, rotation
  rows ``vee(skew(R_meas^T R(q, p)))`` with ``R_meas = reshape(y[3:12], 3, 3)`` (column-major).

Evaluation for ``M`` poses uses fixed-size block maps (:mod:`.blockmap`, any ``M``) and returns
numpy arrays. No CasADi Function is built inside an evaluation.
"""
from __future__ import annotations

from collections.abc import Mapping
from functools import cached_property, lru_cache
from threading import Lock

import casadi as ca
import numpy as np

from ..model.layout import ParameterLayout, kinematic_names, kinematic_slices, kinematic_vector
from ..model.robot import URDF, Robot
from .blockmap import block_call
from .joint_origin import sx_chain
from .kernel_cache import cached_functions
from .sx_transforms import sx_frame, sx_link

MEASURES = ("position", "pose")
CSE = {"cse": True}
"""Options of every Function: common subexpressions eliminated once, at build time."""


def rows_per_pose(measure: str) -> int:
    """3 for position, 6 for pose measurements."""
    return 3 if measure == "position" else 6


def symbolic_fk(robot: Robot, q, p, *, base: bool = True, tool: bool = True):
    """Symbolic ``T_base_tool`` (SX 4x4) for symbols ``q`` (n_joints) and ``p`` (n_kin).

    DH/MDH robots chain link transforms (paper eq. 4); joint-origin robots chain joint origins
    and axis motions (:mod:`optcal.kinematics.joint_origin`).

    With ``base=False`` (``tool=False``) the base (tool) frame is the robot's fixed frame as a
    numeric constant and the matching entries of ``p`` are not used: the expression, and its
    Jacobian, are then three times cheaper.
    """
    T = sx_chain(robot, q, p) if robot.convention == URDF else _dh_chain(robot, q, p)
    fixed = kinematic_vector(robot)
    slices = kinematic_slices(robot)
    base_T = sx_frame(*[(p if base else fixed)[i] for i in range(slices.base.start, slices.base.stop)])
    tool_T = sx_frame(*[(p if tool else fixed)[i] for i in range(slices.tool.start, slices.tool.stop)])
    return base_T @ T @ tool_T


def _dh_chain(robot: Robot, q, p):
    """``A_1 ... A_N`` (SX 4x4) of a DH/MDH robot (joint blocks of ``p``: :func:`kinematic_slices`)."""
    T = None
    slices = kinematic_slices(robot)
    for i, (joint, block) in enumerate(zip(robot.joints, slices.joints)):
        k = block.start
        d, theta, a, alpha = p[k], p[k + 1], p[k + 2], p[k + 3]
        beta = p[k + 4] if joint.beta is not None else None
        if joint.is_revolute:
            theta = theta + q[i]
        else:
            d = d + q[i]
        A = sx_link(robot.convention, d, theta, a, alpha, beta)
        T = A if T is None else T @ A
    return T


def vee_skew(M):
    """``vee(skew(M))`` of an SX ``(3, 3)``, ``(3,)``: the SX twin of :func:`optcal.transforms.rotation_error`."""
    return 0.5 * ca.vertcat(M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1])


class RobotKinematics:
    """Compiled (CasADi VM) kinematics of one robot.

    Parameters
    ----------
    robot : Robot
    base, tool : bool
        Whether the base / tool frame entries of ``p`` are symbolic (calibrated). When false,
        the robot's own frame is built in as a constant and those entries of ``p`` are ignored.

    Attributes
    ----------
    fk_function, jac_function : casadi.Function
        ``T_base_tool(q, p)`` and ``J_pose(q, p)``.
    pos_jac_function : casadi.Function
        ``J_position(q, p)`` (the position rows of ``J_pose``).
    residual_functions : Mapping
        ``{'position' | 'pose': casadi.Function}`` returning ``(r, dr_dp)``.

    Each Function is built on first use (building one costs milliseconds of a command's start-up);
    ``fk_function``, ``jac_function`` and ``pos_jac_function`` are read from the kernel cache
    (:mod:`optcal.kinematics.kernel_cache`) when an earlier process built them, and the symbolic
    graph is then never built. ``residual_functions`` are built (they are composed into other
    Functions, :func:`optcal.problem.backends.pose_residual_function`, whose own results are
    cached).
    """

    def __init__(self, robot: Robot, base: bool = False, tool: bool = False):
        self.robot = robot
        self.base, self.tool = base, tool
        self.n_q = robot.n_joints
        self.names = kinematic_names(robot)
        self.n_kin = len(self.names)
        self.residual_functions = _Residuals(self)

    def __reduce__(self):  # rebuilt where unpickled (CasADi's SX expressions do not pickle)
        return (kinematics_for, (self.robot, self.base, self.tool))

    @cached_property
    def _sx(self) -> tuple:
        """``(q, p, T, dpos/dp)``: the symbols, the SX forward kinematics and its position Jacobian
        (built on first use: the Functions below usually come from the kernel cache)."""
        q = ca.SX.sym("q", self.n_q)
        p = ca.SX.sym("p", self.n_kin)
        T = symbolic_fk(self.robot, q, p, base=self.base, tool=self.tool)
        return q, p, T, ca.jacobian(T[:3, 3], p)

    def _kernel(self, name: str, build) -> ca.Function:
        """The Function ``name`` built by ``build()``, through the kernel cache
        (:mod:`optcal.kinematics.kernel_cache`: a later process reads it instead of building it)."""
        args = (self.robot, self.base, self.tool, name)
        return cached_functions("kinematics", args, lambda: {name: build()})[name]

    # ---- the Functions, each built on first use (a position fit never builds the pose ones) ----
    @cached_property
    def fk_function(self) -> ca.Function:
        def build():
            q, p, T, _ = self._sx
            return ca.Function("T_base_tool", [q, p], [ca.densify(T)], ["q", "p"], ["T_base_tool"], CSE)
        return self._kernel("T_base_tool", build)

    @cached_property
    def jac_function(self) -> ca.Function:
        def build():
            q, p, T, J_pos = self._sx
            R = T[:3, :3]
            J_R = ca.jacobian(ca.vec(R), p)  # d vec(R) / dp, column-major: rows 3c..3c+2 = column c
            J_rot = ca.vertcat(R[:, 2].T @ J_R[3:6, :], R[:, 0].T @ J_R[6:9, :], R[:, 1].T @ J_R[0:3, :])
            return ca.Function("J_pose", [q, p], [ca.densify(ca.vertcat(J_pos, J_rot))], ["q", "p"], ["J_pose"],
                               CSE)
        return self._kernel("J_pose", build)

    @cached_property
    def pos_jac_function(self) -> ca.Function:
        def build():
            q, p, _, J_pos = self._sx
            return ca.Function("J_position", [q, p], [ca.densify(J_pos)], ["q", "p"], ["J_position"], CSE)
        return self._kernel("J_position", build)

    def _residual_function(self, measure: str) -> ca.Function:
        q, p, T, _ = self._sx
        pos, R = T[:3, 3], T[:3, :3]
        if measure == "position":
            y = ca.SX.sym("y", 3)
            r = pos - y
        else:
            y = ca.SX.sym("y", 12)
            r = ca.vertcat(pos - y[0:3], vee_skew(ca.reshape(y[3:12], 3, 3).T @ R))
        return ca.Function(f"residual_{measure}", [q, p, y], [ca.densify(r), ca.densify(ca.jacobian(r, p))],
                           ["q", "p", "y"], ["r", "dr_dp"], CSE)

    # ---- mapping ------------------------------------------------------------------------
    def _blockwise(self, fun: ca.Function):
        """Block evaluator of ``fun`` over any number of poses (``p``, input 1, shared)."""
        return block_call(fun, shared=(1,))

    def _mapped(self, fun: ca.Function, m: int) -> ca.Function:
        """``fun.map(m)`` (one pose count; for tests and benchmarks, not cached)."""
        return fun.map(f"map{m}_{fun.name()}", "serial", m, [1], [])

    @staticmethod
    def call(fun: ca.Function, *args) -> list:
        """Evaluate ``fun`` on numpy inputs without DM conversion (CasADi FunctionBuffer).

        Each argument is passed as its column-major nonzeros: a mapped ``(n, M)`` input is the
        C-order ravel of the ``(M, n)`` array. Outputs (dense) come back as flat column-major
        numpy arrays. Converting a large DM to numpy costs more than evaluating it.
        """
        buf, run = fun.buffer()
        keep = []
        for i, a in enumerate(args):
            a = np.ascontiguousarray(a, dtype=float).ravel()
            if a.size != fun.nnz_in(i):
                raise ValueError(f"{fun.name()}: input {i} has {a.size} values, expected {fun.nnz_in(i)}")
            keep.append(a)
            buf.set_arg(i, memoryview(a))
        outs = [np.empty(fun.nnz_out(i)) for i in range(fun.n_out())]
        for i, o in enumerate(outs):
            buf.set_res(i, memoryview(o))
        run()
        return outs

    @staticmethod
    def _columns(Q, n):
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        if Q.shape[1] != n:
            raise ValueError(f"expected joint values of shape (M, {n}), got {Q.shape}")
        return Q

    # ---- numeric evaluation -------------------------------------------------------------
    def fk(self, Q, p) -> np.ndarray:
        """Tool poses ``T_base_tool``, ``(M, n_joints), (n_kin,) -> (M, 4, 4)``."""
        Q = self._columns(Q, self.n_q)
        (out,) = self._blockwise(self.fk_function)(len(Q), Q, p)
        return out.reshape(len(Q), 4, 4).transpose(0, 2, 1)

    def positions(self, Q, p) -> np.ndarray:
        """Tool positions, ``(M, n_joints) -> (M, 3)``."""
        return self.fk(Q, p)[:, :3, 3]

    def pose_jacobian(self, Q, p) -> np.ndarray:
        """``J_pose`` for M poses, ``(M, 6, n_kin)`` (position base frame, rotation end frame)."""
        Q = self._columns(Q, self.n_q)
        (out,) = self._blockwise(self.jac_function)(len(Q), Q, p)
        return out.reshape(len(Q), self.n_kin, 6).transpose(0, 2, 1)

    def position_jacobian(self, Q, p) -> np.ndarray:
        """Position rows of the Jacobian, ``(M, 3, n_kin)``."""
        Q = self._columns(Q, self.n_q)
        (out,) = self._blockwise(self.pos_jac_function)(len(Q), Q, p)
        return out.reshape(len(Q), self.n_kin, 3).transpose(0, 2, 1)

    def identification_jacobian(self, Q, layout: ParameterLayout, measure: str = "position",
                                dp=None) -> np.ndarray:
        """Stacked identification Jacobian for a layout (paper eq. 35).

        Parameters
        ----------
        Q : array_like, shape ``(M, n_joints)``
        layout : ParameterLayout
            Selects and orders the columns.
        measure : {'position', 'pose'}
        dp : array_like, shape ``(n,)``, optional
            Errors at which to linearize (default: nominal).

        Returns
        -------
        ndarray, shape ``(M * rows, n)`` with rows = 3 (position) or 6 (pose), pose by pose.
        """
        if (layout.calibrates_base and not self.base) or (layout.calibrates_tool and not self.tool):
            raise ValueError("these kinematics hold the base/tool frame fixed; use kinematics_for(layout)")
        p = layout.expand(np.zeros(layout.n) if dp is None else dp)
        J = self.position_jacobian(Q, p) if measure == "position" else self.pose_jacobian(Q, p)
        return J[:, :, list(layout.columns)].reshape(-1, layout.n)

    def residuals(self, Q, p, Y, measure: str):
        """Residuals and their Jacobian for M measurements.

        Parameters
        ----------
        Q : (M, n_joints)
        p : (n_kin,)
        Y : (M, 3) for position, (M, 12) for pose (position, then R_meas column-major)
        measure : {'position', 'pose'}

        Returns
        -------
        r : ndarray, shape ``(M, rows)``
        dr_dp : ndarray, shape ``(M, rows, n_kin)``
        """
        Q = self._columns(Q, self.n_q)
        rows = rows_per_pose(measure)
        width = 3 if measure == "position" else 12
        r, J = self._blockwise(self.residual_functions[measure])(len(Q), Q, p,
                                                                 np.asarray(Y, dtype=float).reshape(len(Q), width))
        return r.reshape(len(Q), rows), J.reshape(len(Q), self.n_kin, rows).transpose(0, 2, 1)


class _Residuals(Mapping):
    """``{'position' | 'pose': casadi.Function}`` of a :class:`RobotKinematics`, each built on first use."""

    def __init__(self, kin: RobotKinematics):
        self._kin, self._built, self._lock = kin, {}, Lock()

    def __getitem__(self, measure: str) -> ca.Function:
        if measure not in MEASURES:
            raise KeyError(measure)
        with self._lock:
            if measure not in self._built:
                self._built[measure] = self._kin._residual_function(measure)
            return self._built[measure]

    def __iter__(self):
        return iter(MEASURES)

    def __len__(self) -> int:
        return len(MEASURES)

    def __reduce__(self):
        return (_residuals_of, (self._kin,))


def _residuals_of(kin: RobotKinematics) -> _Residuals:
    return kin.residual_functions


@lru_cache(maxsize=64)
def _cached(robot: Robot, base: bool, tool: bool) -> RobotKinematics:
    return RobotKinematics(robot, base, tool)


def kinematics_for(robot_or_layout, base: bool | None = None, tool: bool | None = None) -> RobotKinematics:
    """The :class:`RobotKinematics` for a robot (or a layout's robot and frames), built once.

    Parameters
    ----------
    robot_or_layout : Robot or ParameterLayout
        A layout decides ``base``/``tool`` from its parameters unless they are given.
    """
    if isinstance(robot_or_layout, ParameterLayout):
        robot = robot_or_layout.robot
        base = robot_or_layout.calibrates_base if base is None else base
        tool = robot_or_layout.calibrates_tool if tool is None else tool
    else:
        robot = robot_or_layout
    return _cached(robot, bool(base), bool(tool))


def scaled_jacobian(J: np.ndarray, layout: ParameterLayout, measure: str) -> np.ndarray:
    """Jacobian with columns and rotation rows scaled to comparable units.

    Columns are multiplied by :meth:`ParameterLayout.column_scales` (angles by ``1/L``);
    for pose data the rotation rows (every 4th to 6th row of each pose) by ``L``.

    Parameters
    ----------
    J : ndarray, shape ``(M * rows, n)``
    """
    L = layout.robot.characteristic_length()
    Js = J * layout.column_scales(L)[None, :]
    if measure == "pose":
        Js = Js.reshape(-1, 6, layout.n).copy()
        Js[:, 3:, :] *= L
        Js = Js.reshape(-1, layout.n)
    return Js
