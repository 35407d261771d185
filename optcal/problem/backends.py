"""Evaluation back ends of the raw (unweighted) residual ``f(q, p) - y`` and ``d/dp``.

Both return, for the kinematic vector ``p`` ``(n_kin,)``, the raw residual ``(M, rows)`` and its
Jacobian with respect to the chosen kinematic-vector columns ``(M, rows, n_x)``, or the same
block by block (:meth:`blocks`, fixed-size pose blocks: memory ``O(block)``, used by
:mod:`optcal.problem.reduction`):

* :class:`CasadiBackend` (``'casadi'``, the CasADi VM; ``'casadi-c'``, the same Function as
  generated C compiled once and cached on disk, :mod:`optcal.kinematics.codegen`): the robot's
  CasADi ``residual_functions[measure]`` composed with ``p = p0 + E x`` and differentiated with
  respect to the variables only (:func:`pose_residual_function`, cached per structure), mapped
  over fixed-size pose blocks (:mod:`optcal.kinematics.blockmap`: one map per block size serves
  every pose count; nothing is built per call, per iteration or per trial);
* :class:`NumpyBackend` (``'numpy'``): the closed form of
  :func:`optcal.kinematics.vectorized.fk_and_jacobian` (position rows: ``dp_E``; rotation rows:
  ``r_rot = vee(skew(A))`` with ``A = R_meas^T R``, whose derivative along an end-frame small
  rotation ``delta`` is ``1/2 (tr(A) I - A^T) delta``), evaluated in blocks of
  :data:`NUMPY_BLOCK` poses. Agrees with CasADi to round-off (tests).

``'auto'`` (the default of :class:`~optcal.problem.CalibrationProblem`) is resolved once per
process by :func:`resolve_backend`: generated C when a C compiler works, else the numpy closed
form, else the VM.

Rows are pose by pose: position ``x, y, z``, then (pose) rotation ``rx, ry, rz`` (radians).
"""
from __future__ import annotations

import threading
from functools import lru_cache

import casadi as ca
import numpy as np

from ..kinematics import kinematics_for
from ..kinematics.blockmap import SmallCall, block_call, default_engine, fallback_warning
from ..kinematics.codegen import compiled
from ..kinematics.hoist import Hoisted, hoisted, joint_features
from ..kinematics.kernel_cache import cached_functions
from ..kinematics.vectorized import fk_and_jacobian
from ..measurement_types.registry import measure_type, rotation_rows
from ..model.layout import kinematic_vector
from ..model.robot import has_joint_terms

BACKENDS = ("auto", "casadi", "casadi-c", "numpy")
NUMPY_BLOCK = 4096
"""Poses per block of the numpy back end (the closed form's temporaries stay small)."""


CLOSED_FORM_CONVENTIONS = ("dh", "mdh", "urdf")
"""Robot conventions the numpy closed form (:mod:`optcal.kinematics.vectorized`) implements."""


def resolve_backend(name: str, robot=None) -> str:
    """The back end ``name`` stands for: ``'auto'`` is ``'casadi-c'`` when generated C works
    (:func:`optcal.kinematics.blockmap.default_engine`), else ``'numpy'`` (``'casadi'``, the VM,
    for a ``robot`` whose convention the closed form does not implement); ``'casadi-c'`` without
    working generated C is ``'casadi'`` (one warning), so results record what ran; other names
    are kept."""
    if name == "casadi-c" and default_engine() != "c":  # recorded as what runs: the VM, said once
        fallback_warning("no working C compiler for backend 'casadi-c'")
        return "casadi"
    if name != "auto":
        return name
    if default_engine() == "c":
        return "casadi-c"
    if robot is not None and (getattr(robot, "convention", "dh") not in CLOSED_FORM_CONVENTIONS
                              or has_joint_terms(robot)):  # compliance / scale: CasADi only
        return "casadi"
    return "numpy"


@lru_cache(maxsize=64)
def pose_residual_function(robot, base: bool, tool: bool, measure: str, columns: tuple,
                           jacobian: bool = True, transposed: bool = False):
    """Per-pose CasADi Function ``(x (n_x,), q (N,), y (ydim,)) -> (r (rows,), dr_dx (rows, n_x))``.

    The raw residual of ``kinematics_for(robot, base, tool).residual_functions[measure]`` at
    ``p = p0 + E x`` (``E`` selects the kinematic-vector ``columns``) and its AD Jacobian with
    respect to ``x`` (SX, only the wanted columns are differentiated; dense outputs). With
    ``jacobian=False`` only ``r``. With ``transposed`` the Jacobian output is ``dr_dx^T``
    ``(n_x, rows)``: CasADi stores it column-major, so ``M`` mapped poses are the C-order
    ``(M * rows, n_x)`` stacked Jacobian itself (no transposing copy). Built once per structure
    (cached; across processes in the kernel cache, :mod:`optcal.kinematics.kernel_cache`).
    """
    args = (robot, base, tool, measure, tuple(columns), jacobian, transposed, measure_type(measure).y_width({}))
    return cached_functions("pose_residual", args, lambda: {"f": _pose_residual(*args)}, (__name__,))["f"]


def _pose_residual(robot, base, tool, measure, columns, jacobian, transposed, ydim):
    kin = kinematics_for(robot, base=base, tool=tool)
    n_x = len(columns)
    x = ca.SX.sym("x", n_x)
    q = ca.SX.sym("q", robot.n_joints)
    y = ca.SX.sym("y", ydim)
    E = np.zeros((kin.n_kin, n_x))
    E[list(columns), np.arange(n_x)] = 1.0
    p = ca.DM(kinematic_vector(robot)) + ca.mtimes(ca.DM(E), x)
    r = kin.residual_functions[measure](q, p, y)[0]
    outs, names = [ca.densify(r)], ["r"]
    if jacobian:
        J = ca.jacobian(r, x)
        outs.append(ca.densify(J.T if transposed else J))
        names.append("dr_dx_T" if transposed else "dr_dx")
    tag = f"residual{('_jact' if transposed else '_jac') if jacobian else ''}_{measure}"
    return ca.Function(tag, [x, q, y], outs, ["x", "q", "y"], names, {"cse": True})


@lru_cache(maxsize=64)
def hoisted_pose_function(robot, base: bool, tool: bool, measure: str, columns: tuple, jacobian: bool):
    """:func:`pose_residual_function` (Jacobian transposed) rewritten without pose-independent
    work (:func:`optcal.kinematics.hoist.hoisted`), or None when it cannot be. Cached (across
    processes in the kernel cache: a later process reads ``g`` and ``pre`` without building
    the residual)."""
    def build():
        h = hoisted(pose_residual_function(robot, base, tool, measure, columns, jacobian, transposed=jacobian))
        return {} if h is None else {"g": h.g, "pre": h.pre}

    args = (robot, base, tool, measure, tuple(columns), jacobian, measure_type(measure).y_width({}))
    funs = cached_functions("hoisted_residual", args, build, (__name__,))
    return Hoisted(funs["g"], funs["pre"]) if funs else None


@lru_cache(maxsize=4)
def residual_jacobian_map(robot, base: bool, tool: bool, measure: str, columns: tuple, n_poses: int,
                          compile_c: bool = False, jacobian: bool = True):
    """CasADi Function ``(x (n_x,), Q (N, M), Y (ydim, M)) -> (r (rows, M), J (rows, M * n_x))``:
    :func:`pose_residual_function` mapped serially over ``M = n_poses`` poses with ``x`` shared,
    for symbolic models (:mod:`optcal.problem.casadi_model`); numeric evaluation uses blocks.
    Few are kept (a map's size grows with ``M``). ``compile_c`` compiles it (generated C).
    """
    pose_fun = pose_residual_function(robot, base, tool, measure, columns, jacobian)
    tag = pose_fun.name()
    mapped = pose_fun.map(f"{tag}_map{n_poses}", "serial", int(n_poses), [0], [])
    if compile_c:
        mapped = compiled(mapped)
    return mapped


class Backend:
    """The evaluation interface of both back ends, with a memo of the last raw residuals.

    Subclasses set ``name``, ``m`` (poses), ``rows`` and implement :meth:`_blocks`,
    :meth:`_residual` and :meth:`_residual_and_jacobian`. The raw residuals of the last
    :data:`MEMO_SIZE` kinematic vectors evaluated (by any method, a block iteration once it has
    run to its end) are kept, so that the statistics and checks of a solve re-read the residual
    of its final iterate instead of evaluating it again (the residual is a pure function of
    ``p``: a memo, not state). Returned residuals are read-only.
    """

    name = ""

    def __init__(self):
        self._memo = ()  # ((key, raw (M, rows)), ...), newest first; replaced whole (thread-safe)

    def _remember(self, p, raw):
        raw.setflags(write=False)
        self._memo = ((_key(p), raw),) + self._memo[: MEMO_SIZE - 1]
        return raw

    def remembered(self, p):
        """The raw residual ``(M, rows)`` (read-only) at ``p`` when it is in the memo, else None."""
        key = _key(p)
        for k, raw in self._memo:
            if k == key:
                return raw
        return None

    def blocks(self, p, jacobian: bool = True):
        """Yield ``(start, stop, r (n, rows), J (n, rows, n_x) or None)`` per pose block (views of
        the evaluation buffers, valid until the next block)."""
        raw = np.empty((self.m, self.rows))
        for a, b, r, J in self._blocks(p, jacobian):
            raw[a:b] = r
            yield a, b, r, J
        self._remember(p, raw)

    def residual(self, p):
        """Raw residual ``(M, rows)``, read-only (from the memo when ``p`` is in it)."""
        raw = self.remembered(p)
        if raw is None:
            raw = self._remember(p, self._residual(p))
        return raw

    def residual_and_jacobian(self, p):
        """Raw residual ``(M, rows)`` (read-only) and Jacobian ``(M, rows, n_x)``."""
        r, J = self._residual_and_jacobian(p)
        return self._remember(p, r), J


MEMO_SIZE = 2
"""Raw residuals a back end remembers: the last iterate and a rejected trial point after it."""


def _key(p) -> bytes:
    return np.asarray(p, dtype=float).tobytes()


class CasadiBackend(Backend):
    """CasADi AD back end over fixed-size pose blocks (see the module docstring)."""

    def __init__(self, layout, measure, Q, Y, columns, compile_c: bool = False):
        super().__init__()
        kin = kinematics_for(layout)
        self.name = "casadi-c" if compile_c else "casadi"
        self.measure = measure
        self.rows = measure_type(measure).rows({})
        self.n_x = len(columns)
        self.m = len(Q)
        key = (layout.robot, kin.base, kin.tool, measure, tuple(columns))
        self._x_columns = np.asarray(columns, dtype=int)
        self._p0 = layout.nominal_kinematic[self._x_columns]
        self._y = np.ascontiguousarray(Y, dtype=float)
        engine = "c" if compile_c else "vm"
        self._calls, self._pre, self._per_pose = {}, {}, {}
        for jacobian in (True, False):
            h = hoisted_pose_function(*key, jacobian)
            if h is None:  # evaluated as built
                fun, self._per_pose[jacobian] = pose_residual_function(*key, jacobian, transposed=jacobian), "q"
            else:  # g(pre(x), [q, cos q, sin q], y)
                fun, self._pre[jacobian], self._per_pose[jacobian] = h.g, h.pre, "qcs"
            self._calls[jacobian] = block_call(fun, shared=(0,), engine=engine)
        self._inputs = {"q": np.ascontiguousarray(Q, dtype=float)}
        if "qcs" in self._per_pose.values():
            self._inputs["qcs"] = joint_features(Q)
            if "q" not in self._per_pose.values():
                del self._inputs["q"]
        self._local = threading.local()  # bound buffers per thread: concurrent solves never share
        for call in self._calls.values():  # maps built here, not inside the first solve; bound on use
            call.prepare(self.m)

    def _bound(self, jacobian: bool):
        bound = getattr(self._local, "bound", None)
        if bound is None:
            bound = self._local.bound = {}
        if jacobian not in bound:
            per_pose = self._inputs[self._per_pose[jacobian]]
            pre = self._pre.get(jacobian)
            bound[jacobian] = (self._calls[jacobian].bind(self.m, {1: per_pose, 2: self._y}),
                               None if pre is None else SmallCall(pre))
        return bound[jacobian]

    def _shared(self, p, jacobian: bool):
        """The bound evaluation and its shared input for the kinematic vector ``p``."""
        bound, pre = self._bound(jacobian)
        x = np.asarray(p, dtype=float)[self._x_columns] - self._p0
        return bound, {0: x if pre is None else pre(x)}

    def _blocks(self, p, jacobian):
        bound, shared = self._shared(p, jacobian)
        for a, b, outs in bound.blocks(shared):
            r = outs[0].reshape(b - a, self.rows)
            J = outs[1].reshape(b - a, self.rows, self.n_x) if jacobian else None
            yield a, b, r, J

    def _residual(self, p):
        bound, shared = self._shared(p, False)
        (r,) = bound(shared)
        return r.reshape(self.m, self.rows)

    def _residual_and_jacobian(self, p):
        bound, shared = self._shared(p, True)
        r, J = bound(shared)
        return r.reshape(self.m, self.rows), J.reshape(self.m, self.rows, self.n_x)


class NumpyBackend(Backend):
    """Closed-form numpy back end, in blocks of :data:`NUMPY_BLOCK` poses (see the module docstring)."""

    name = "numpy"

    def __init__(self, layout, measure, Q, Y, columns):
        super().__init__()
        self.robot = layout.robot
        self.measure = measure
        self.rows = measure_type(measure).rows({})
        self.Q, self.Y = np.asarray(Q, dtype=float), np.asarray(Y, dtype=float)
        self.m = len(self.Q)
        self.columns = list(columns)

    def _block(self, a, b, p, jacobian):
        """Raw residual ``(n, rows)`` and Jacobian ``(n, rows, n_x)`` (or None) of poses ``a:b``."""
        pose = rotation_rows(self.measure)
        T, J = fk_and_jacobian(self.robot, self.Q[a:b], p, want_jacobian=jacobian, columns=self.columns,
                               position_only=not pose)
        r = T[:, :3, 3] - self.Y[a:b, :3]
        if not pose:
            return r, J
        R_meas = self.Y[a:b, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
        A = np.einsum("mji,mjk->mik", R_meas, T[:, :3, :3])  # R_meas^T R
        r = np.hstack([r, 0.5 * np.stack([A[:, 2, 1] - A[:, 1, 2], A[:, 0, 2] - A[:, 2, 0],
                                          A[:, 1, 0] - A[:, 0, 1]], axis=1)])
        if jacobian:
            tr = np.trace(A, axis1=1, axis2=2)
            D = 0.5 * (tr[:, None, None] * np.eye(3)[None] - A.transpose(0, 2, 1))
            J[:, 3:, :] = np.einsum("mij,mjk->mik", D, J[:, 3:, :])
        return r, J

    def _each_block(self, p, jacobian):
        for a in range(0, self.m, NUMPY_BLOCK):
            b = min(a + NUMPY_BLOCK, self.m)
            yield (a, b, *self._block(a, b, p, jacobian))

    _blocks = _each_block

    def _residual(self, p):
        return np.concatenate([r for _, _, r, _ in self._each_block(p, False)])

    def _residual_and_jacobian(self, p):
        r = np.empty((self.m, self.rows))
        J = np.empty((self.m, self.rows, len(self.columns)))
        for a, b, rb, Jb in self._each_block(p, True):
            r[a:b], J[a:b] = rb, Jb
        return r, J


def make_backend(name, layout, measure, Q, Y, columns):
    """The back end ``name`` ('auto', 'casadi', 'casadi-c' (generated C) or 'numpy') for these data."""
    name = resolve_backend(name)
    if name == "casadi-c":
        return CasadiBackend(layout, measure, Q, Y, columns, compile_c=True)
    return {"casadi": CasadiBackend, "numpy": NumpyBackend}[name](layout, measure, Q, Y, columns)
