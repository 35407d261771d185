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

import dataclasses
from collections.abc import Mapping
from functools import lru_cache
from threading import Lock, RLock

import casadi as ca
import numpy as np

from ..model.layout import ParameterLayout, kinematic_names, kinematic_slices, kinematic_vector
from ..model.robot import TERM_FIELDS, URDF, Joint, Robot
from .blockmap import block_call
from .joint_origin import sx_chain
from .kernel_cache import cached_functions
from .sx_transforms import sx_frame, sx_link

MEASURES = ("position", "pose")
CSE = {"cse": True}
"""Options of every Function: common subexpressions eliminated once, at build time."""


class built_once:
    """A cached property built by one thread only: ``functools.cached_property`` without its
    lock (Python 3.12 dropped it) would let two threads (a threaded Dask worker, ``DaskExecutor(
    processes=False)``) build the same CasADi Function twice. The instance's ``_lock`` guards the
    build; once built the value is a plain instance attribute (no lock on reads)."""

    def __init__(self, build):
        self.build, self.name, self.__doc__ = build, build.__name__, build.__doc__

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        with obj._lock:
            if self.name not in obj.__dict__:
                obj.__dict__[self.name] = self.build(obj)
        return obj.__dict__[self.name]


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


def _pose_jacobian(q, p, T, J_pos) -> list:
    """``[J_pose]`` (6, n_kin): the position rows, then the end-frame small rotation from AD of ``R``."""
    R = T[:3, :3]
    J_R = ca.jacobian(ca.vec(R), p)  # d vec(R) / dp, column-major: rows 3c..3c+2 = column c
    J_rot = ca.vertcat(R[:, 2].T @ J_R[3:6, :], R[:, 0].T @ J_R[6:9, :], R[:, 1].T @ J_R[0:3, :])
    return [ca.densify(ca.vertcat(J_pos, J_rot))]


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
    the first three are read from the kernel cache when an earlier process built them (no graph is
    built then); ``residual_functions`` are built (composed into cached ones, :mod:`.kernel_cache`).
    """

    def __init__(self, robot: Robot, base: bool = False, tool: bool = False):
        self.robot = robot
        self.base, self.tool = base, tool
        self.n_q = robot.n_joints
        self.names = kinematic_names(robot)
        self.n_kin = len(self.names)
        self._lock = RLock()  # one build of each Function (built_once), also across threads
        self.residual_functions = _Residuals(self)

    def __reduce__(self):  # rebuilt where unpickled (CasADi's SX expressions do not pickle)
        return (kinematics_for, (self.robot, self.base, self.tool))

    @built_once
    def _sx(self) -> tuple:
        """``(q, p, T, dpos/dp)``: the symbols, the SX forward kinematics and its position Jacobian."""
        q = ca.SX.sym("q", self.n_q)
        p = ca.SX.sym("p", self.n_kin)
        T = symbolic_fk(self.robot, q, p, base=self.base, tool=self.tool)
        return q, p, T, ca.jacobian(T[:3, 3], p)

    def _kernel(self, name: str, outputs) -> ca.Function:
        """The Function ``name(q, p) -> outputs(q, p, T, dpos/dp)``, through the kernel cache
        (:mod:`optcal.kinematics.kernel_cache`: a later process reads it, building no graph)."""
        def build():
            q, p = self._sx[:2]
            return {name: ca.Function(name, [q, p], outputs(*self._sx), ["q", "p"], [name], CSE)}
        return cached_functions("kinematics", (self.robot, self.base, self.tool, name), build)[name]

    # ---- the Functions, each built on first use (a position fit never builds the pose ones) ----
    @built_once
    def fk_function(self) -> ca.Function:
        return self._kernel("T_base_tool", lambda q, p, T, J_pos: [ca.densify(T)])

    @built_once
    def jac_function(self) -> ca.Function:
        return self._kernel("J_pose", _pose_jacobian)

    @built_once
    def pos_jac_function(self) -> ca.Function:
        return self._kernel("J_position", lambda q, p, T, J_pos: [ca.densify(J_pos)])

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
        self._kin, self._built = kin, {}

    def __getitem__(self, measure: str) -> ca.Function:
        if measure not in MEASURES:
            raise KeyError(measure)
        with self._kin._lock:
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


_BUILDING = Lock()


def structure_of(robot: Robot, base: bool, tool: bool) -> Robot:
    """``robot`` with every value its kinematics take as a parameter (``p``) set to 0: the key of
    :func:`kinematics_for`'s cache, and the robot the kinematics are built from.

    What stays is what a :class:`RobotKinematics` builds in: the convention, the joints' types,
    names and optional fields (``beta``, scale, coupling, compliance: present or not), URDF axes
    and gravity loads, and the base (tool) frame when it is not symbolic (``base=False``). The
    joint values, the joint limits (unused by kinematics) and the symbolic frames are zeroed, so
    robots that differ only there (the nominal and a calibrated robot, one robot's sessions) share
    one set of compiled Functions.
    """
    return robot.replace(joints=tuple(_zeroed(j) for j in robot.joints),
                         base=None if base else robot.base, tool=None if tool else robot.tool)


def _zeroed(joint):
    """A joint with its kinematic values (and limits) 0, its optional fields kept present or absent."""
    if isinstance(joint, Joint):  # DH / MDH
        return dataclasses.replace(joint, d=0.0, theta=0.0, a=0.0, alpha=0.0, limits=(0.0, 0.0),
                                   beta=None if joint.beta is None else 0.0)
    terms = {f: 0.0 for f in TERM_FIELDS if getattr(joint, f) is not None}
    return dataclasses.replace(joint, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0), offset=0.0, limits=(0.0, 0.0),
                               **terms)


@lru_cache(maxsize=64)
def _cached(robot: Robot, base: bool, tool: bool) -> RobotKinematics:
    return _by_structure(structure_of(robot, base, tool), base, tool)


@lru_cache(maxsize=64)
def _by_structure(structure: Robot, base: bool, tool: bool) -> RobotKinematics:
    return RobotKinematics(structure, base, tool)


def kinematics_for(robot_or_layout, base: bool | None = None, tool: bool | None = None) -> RobotKinematics:
    """The :class:`RobotKinematics` for a robot (or a layout's robot and frames), built once per
    structure (:func:`structure_of`: robots that differ only in values ``p`` carries share it).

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
    with _BUILDING:  # lru_cache alone lets two threads build the same kinematics at once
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
