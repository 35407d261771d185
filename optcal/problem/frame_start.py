"""Closed-form starting frames: where the measurement (base) and tool frames are, before any
iteration.

A measurement frame is usually far from the robot file's base (a tracker 2 m away, yawed by
135 deg; a camera looking down) and a tool is often rotated on the flange. Started at the file's
frames, a local solver then stops in a local minimum (the rotation residual
``vee(skew(R_meas^T R))`` is not monotonic beyond 90 deg) or moves the frame into joint 1.
:func:`frame_start` solves for the frames in closed form on the **nominal** chain
``A_i = A_1(q_i) ... A_N(q_i)`` (flange in the robot base, ``(M, 4, 4)``), with the model

.. code-block:: text

    T_i = B A_i X        (measured tool pose T_i; base B, tool X)

Position data (``y_i = R_B (R_Ai t_X + t_Ai) + t_B``):

* base and tool: every coordinate of ``y_i`` is linear in the 13 features
  ``phi_i = (t_Ai, vec R_Ai, 1)``, with coefficients ``R_B``, ``W = [R_B[:, j] t_X[k]]`` and
  ``t_B`` (least squares, ``(M, 13)``). ``R_B`` is then the nearest rotation of its estimate,
  ``t_X`` read from ``W``, and alternating rigid registration (Kabsch/Umeyama by SVD of the
  points ``R_Ai t_X + t_Ai``) and linear least squares for ``t_X`` polish the result (a block
  descent on the same cost, at most :data:`SWEEPS` sweeps). When the features are rank
  deficient (a planar arm) the alternation starts from the file's tool offset;
* base only: Kabsch of the points ``A_i X`` onto ``y_i``;
* tool only: ``R_Ai t_X = B^-1 y_i - t_Ai`` by linear least squares.
  Positions do not see the tool orientation: it stays at the file's.

Pose data (rotations first, then translations):

* base and tool: ``R_B R_Ai = R_Ti R_X^T`` is linear and homogeneous in ``(R_B, R_X^T)``:
  ``[(R_Ai^T kron I), -(I kron R_Ti)] [vec R_B; vec R_X^T] = 0`` (column-major ``vec``); the
  singular vector of the smallest singular value of the stacked ``(9M, 18)`` matrix, scaled to
  ``det R_B = 1`` and projected onto rotations, is the closed-form solution of the
  robot-world/hand-eye problem ``AX = YB`` (Kronecker least squares; Shah, "Solving the
  robot-world/hand-eye calibration problem using the Kronecker product", J. Mech. Rob. 2013),
  polished by alternating orthogonal Procrustes on ``sum ||R_B R_Ai R_X - R_Ti||_F^2``. Then
  ``t_Ti - R_B t_Ai = t_B + R_B R_Ai t_X`` by linear least squares. When every ``R_Ai`` turns
  about one axis (SCARA, planar arms) the rotations leave ``R_B`` free about that axis, so a
  second candidate takes ``R_B`` from the positions' registration (and ``R_X`` by Procrustes);
  the candidate with the lower pose cost is the start;
* base only / tool only: one orthogonal Procrustes problem, then linear least squares.

Every rotation of any size is found (no iteration starts from the file's rotation). A frame is
solved only when all its parameters are free (for position data: the tool's ``x, y, z``); a
frame held (partly) fixed keeps the file's values.

The start is expressed as **errors** of the layout (:attr:`FrameStart.dp`, ``p = p0 + E dp``
with ``p0`` the file's kinematic vector): ``dp`` of ``base_*`` / ``tool_*`` is the start frame
minus the file's frame (roll/pitch/yaw: the smallest difference, each angle being 2 pi
periodic), joint errors are 0. So the robot file stays the reference of every
error, a bound or prior a user puts on a frame parameter is relative to the file's frame, and the
calibrated robot file carries the full frames (:meth:`ParameterLayout.apply`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ProblemError
from ..transforms import frame_matrix, matrix_to_rpy
from ..kinematics.vectorized import fk
from ..measurement_types.registry import rotation_rows
from ..model.layout import BASE_NAMES, TOOL_NAMES, kinematic_slices
from ..model.robot import Frame

SWEEPS = 200
"""Most alternation sweeps of the polishing steps (they stop earlier when the cost settles)."""

RANK_RTOL = 1e-10
"""Relative singular-value tolerance of the closed-form linear systems."""



@dataclass(frozen=True, eq=False)
class FrameStart:
    """Closed-form starting frames of one layout on one measurement set.

    Attributes
    ----------
    dp : ndarray, shape ``(n,)``
        Start errors of the layout (frame entries: start minus file frame, angles wrapped into
        ``[-pi, pi)``; joints: 0).
    base, tool : Frame or None
        The start frames (internal units), None when that frame is not solved for.
    method : str
        ``'registration'`` (position data), ``'hand-eye'`` (pose data) or ``'nominal'``.
    position_rms : float or None
        RMS position error of the nominal chain in the start frames (robot length unit); None
        when no frame is solved for (not evaluated).
    """

    dp: np.ndarray
    base: Frame | None
    tool: Frame | None
    method: str
    position_rms: float | None

    def to_json(self, robot) -> dict:
        """``{"method", "position_rms", "base": {"xyz", "rpy"} | null, "tool": ...}`` (file units)."""
        def frame(f):
            return None if f is None else {"xyz": list(f.xyz), "rpy": [v * robot.angle_factor for v in f.rpy]}

        return {"method": self.method, "position_rms": self.position_rms, "base": frame(self.base),
                "tool": frame(self.tool)}


def nearest_rotation(H) -> np.ndarray:
    """Rotation ``R`` maximizing ``trace(R^T H)`` (orthogonal Procrustes, det = +1), ``(3, 3)``."""
    U, _, Vt = np.linalg.svd(H)
    return U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt)) or 1.0]) @ Vt


def kabsch(P, Y):
    """Rigid motion ``(R, t)`` minimizing ``sum ||R p_i + t - y_i||^2`` for ``P, Y`` ``(M, 3)``."""
    pc, yc = P.mean(0), Y.mean(0)
    R = nearest_rotation((Y - yc).T @ (P - pc))
    return R, yc - R @ pc


def _lstsq(A, b):
    return np.linalg.lstsq(A, b, rcond=None)[0]


def _full_rank(A) -> bool:
    s = np.linalg.svd(A, compute_uv=False)
    return bool(s.size and s[-1] > RANK_RTOL * s[0])


def _points(RA, tA, tX):
    return np.einsum("mij,j->mi", RA, tX) + tA


def _tool_offset(RA, tA, RB, tB, Y):
    """``t_X`` of ``R_B (R_Ai t_X + t_Ai) + t_B = y_i`` by linear least squares, ``(3,)``."""
    rhs = (Y - tB) @ RB - tA
    return _lstsq(RA.reshape(-1, 3), rhs.reshape(-1))


def _position_both(RA, tA, Y, tX_file):
    """Base ``(R_B, t_B)`` and tool offset ``t_X`` from positions (module docstring)."""
    m = len(Y)
    Phi = np.hstack([tA, RA.reshape(m, 9), np.ones((m, 1))])
    tX = np.array(tX_file, dtype=float)
    if m >= 13 and _full_rank(Phi):
        B = _lstsq(Phi, Y)                      # (13, 3): rows R_B^T, W^T, t_B
        RB = nearest_rotation(B[:3].T)
        W = B[3:12].T.reshape(3, 3, 3)          # W[:, j, k] = R_B[:, j] t_X[k]
        tX = np.einsum("cj,cjk->k", RB, W) / 3.0
    cost = np.inf
    for _ in range(SWEEPS):
        RB, tB = kabsch(_points(RA, tA, tX), Y)
        tX = _tool_offset(RA, tA, RB, tB, Y)
        new = float(np.sum((_points(RA, tA, tX) @ RB.T + tB - Y) ** 2))
        if new >= cost * (1.0 - 1e-15):   # settled (block descent never increases the cost)
            break
        cost = new
    return RB, tB, tX


def _kronecker_rotations(RA, RT):
    """``(R_B, R_X)`` of ``R_B R_Ai R_X = R_Ti`` by Kronecker least squares (module docstring)."""
    m = len(RA)
    I3 = np.eye(3)
    kron_A = np.einsum("mca,bd->mabcd", RA, I3).reshape(m, 9, 9)      # kron(R_Ai^T, I) per pose
    kron_T = np.einsum("ac,mbd->mabcd", I3, RT).reshape(m, 9, 9)      # kron(I, R_Ti)
    K = np.concatenate([kron_A, -kron_T], axis=2).reshape(9 * m, 18)
    v = np.linalg.svd(K, full_matrices=False)[2][-1]
    RB = v[:9].reshape(3, 3, order="F")
    sign = np.sign(np.linalg.det(RB)) or 1.0
    return nearest_rotation(sign * RB), nearest_rotation(sign * v[9:].reshape(3, 3, order="F")).T


def _polish_rotations(RA, RT, RB, RX):
    """Alternating Procrustes on ``sum ||R_B R_Ai R_X - R_Ti||_F^2`` from ``(R_B, R_X)``."""
    cost = np.inf
    for _ in range(SWEEPS):
        RB = nearest_rotation(np.einsum("mij,mkj->ik", RT, RA @ RX))
        RX = nearest_rotation(np.einsum("mji,mjk->ik", RB @ RA, RT))
        new = float(np.sum((RB @ RA @ RX - RT) ** 2))
        if new >= cost * (1.0 - 1e-15):   # settled (block descent never increases the cost)
            break
        cost = new
    return RB, RX


def _hand_eye(RA, tA, Y, RT, tX_file):
    """Base and tool ``(R_B, t_B, R_X, t_X)`` from poses (module docstring).

    Two candidate rotations, each polished: the Kronecker solution and, for chains whose
    rotations share one axis (the rotations then leave ``R_B`` free about it), the base rotation
    of the positions' registration; the one with the lower cost (position error plus the rotation
    error times the spread of the positions, squared) wins."""
    m = len(Y)
    ell2 = float(np.mean(np.sum((Y - Y.mean(0)) ** 2, axis=1))) or 1.0
    RB_pos = _position_both(RA, tA, Y, tX_file)[0]
    candidates = [_kronecker_rotations(RA, RT),
                  (RB_pos, nearest_rotation(np.einsum("mji,mjk->ik", RB_pos @ RA, RT)))]
    best, best_cost = None, np.inf
    for RB, RX in candidates:
        RB, RX = _polish_rotations(RA, RT, RB, RX)
        M = np.zeros((3 * m, 6))
        M[:, :3] = np.tile(np.eye(3), (m, 1))
        M[:, 3:] = (RB @ RA).reshape(3 * m, 3)
        rhs = (Y - tA @ RB.T).reshape(-1)
        t = _lstsq(M, rhs)
        cost = float(np.sum((M @ t - rhs) ** 2)) + ell2 * float(np.sum((RB @ RA @ RX - RT) ** 2))
        if cost < best_cost:
            best, best_cost = (RB, t[:3], RX, t[3:]), cost
    return best


def _frame(R, t) -> Frame:
    return Frame(tuple(float(v) for v in t), tuple(float(v) for v in matrix_to_rpy(R)))


def _solve(A, B0, X0, Y, RT, solve_base: bool, solve_tool: bool):
    """Start ``(B, X)`` as ``(4, 4)`` matrices (see the module docstring)."""
    RA, tA = A[:, :3, :3], A[:, :3, 3]
    B, X = B0.copy(), X0.copy()
    if RT is None:  # positions
        if solve_base and solve_tool:
            RB, tB, tX = _position_both(RA, tA, Y, X0[:3, 3])
            B[:3, :3], B[:3, 3], X[:3, 3] = RB, tB, tX
        elif solve_base:
            B[:3, :3], B[:3, 3] = kabsch(_points(RA, tA, X0[:3, 3]), Y)
        elif solve_tool:
            X[:3, 3] = _tool_offset(RA, tA, B0[:3, :3], B0[:3, 3], Y)
        return B, X
    if solve_base and solve_tool:
        B[:3, :3], B[:3, 3], X[:3, :3], X[:3, 3] = _hand_eye(RA, tA, Y, RT, X0[:3, 3])
    elif solve_base:
        C = A @ X0
        RB = nearest_rotation(np.einsum("mij,mkj->ik", RT, C[:, :3, :3]))
        B[:3, :3], B[:3, 3] = RB, np.mean(Y - C[:, :3, 3] @ RB.T, axis=0)
    elif solve_tool:
        C = B0 @ A
        RC, tC = C[:, :3, :3], C[:, :3, 3]
        X[:3, :3] = nearest_rotation(np.einsum("mji,mjk->ik", RC, RT))
        X[:3, 3] = _lstsq(RC.reshape(-1, 3), (Y - tC).reshape(-1))
    return B, X


def frame_start(layout, measurements, measure: str = "position") -> FrameStart:
    """Closed-form base/tool frames of ``layout`` on ``measurements`` (see the module docstring).

    Parameters
    ----------
    layout : ParameterLayout
        Free error parameters; a frame is solved when all its parameters are in it (position
        data: the tool's ``x, y, z``).
    measurements : MeasurementSet
        ``q`` ``(M, N)``, ``positions`` ``(M, 3)`` and, for ``measure='pose'``, ``rotations``
        ``(M, 3, 3)``.
    measure : {'position', 'pose'}
        Which part of the data the fit will use.

    Returns
    -------
    FrameStart
        ``method='nominal'`` and ``dp = 0`` when no frame is solved for (or fewer than 3
        measurements).
    """
    robot = layout.robot
    names = set(layout.names)
    pose = rotation_rows(measure) and measurements.rotations is not None
    solve_base = set(BASE_NAMES) <= names
    solve_tool = set(TOOL_NAMES if pose else TOOL_NAMES[:3]) <= names
    if not (solve_base or solve_tool) or measurements.n_poses < 3:
        return FrameStart(np.zeros(layout.n), None, None, "nominal", None)
    p0 = layout.nominal_kinematic
    slices = kinematic_slices(robot)
    base0, tool0 = p0[slices.base], p0[slices.tool]
    B0 = frame_matrix(base0[:3], base0[3:])
    X0 = frame_matrix(tool0[:3], tool0[3:])
    Q = np.asarray(measurements.q, dtype=float)
    Y = np.asarray(measurements.positions, dtype=float)
    p_chain = p0.copy()
    p_chain[slices.frames] = 0.0
    A = fk(robot, Q, p_chain)                    # flange in the robot base, (M, 4, 4)
    RT = np.asarray(measurements.rotations, dtype=float) if pose else None
    B, X = _solve(A, B0, X0, Y, RT, solve_base, solve_tool)
    base, tool = _frame(B[:3, :3], B[:3, 3]), _frame(X[:3, :3], X[:3, 3])
    p = p0.copy()
    if solve_base:
        p[slices.base] = base.values()
    if solve_tool:  # positions do not see the tool orientation: it keeps the file's values
        width = 6 if pose else 3
        p[slices.tool.start:slices.tool.start + width] = tool.values()[:width]
    dp = p[list(layout.columns)] - p0[list(layout.columns)]
    # every roll/pitch/yaw is 2 pi periodic: the smallest difference to the file's angle
    dp = np.where(layout.angle_mask, np.mod(dp + np.pi, 2.0 * np.pi) - np.pi, dp)
    rms = float(np.sqrt(np.mean(np.sum(((B @ A @ X)[:, :3, 3] - Y) ** 2, axis=1))))
    return FrameStart(dp, base if solve_base else None, tool if solve_tool else None,
                      "hand-eye" if pose else "registration", rms)


START_CHOICES = ("closed-form", "nominal")


def problem_start(layout, measurements, measure: str, start="closed-form") -> FrameStart:
    """The :class:`FrameStart` a :class:`~optcal.problem.CalibrationProblem` uses.

    Parameters
    ----------
    start : {'closed-form', 'nominal'} or FrameStart
        ``'closed-form'``: :func:`frame_start` on the problem's measurements; ``'nominal'``: the
        file's frames (``dp = 0``); a :class:`FrameStart` is used as it is.

    Raises
    ------
    ProblemError
        An unknown ``start`` or a :class:`FrameStart` of another layout.
    """
    if isinstance(start, FrameStart):
        if start.dp.shape != (layout.n,):
            raise ProblemError(f"start: a frame start of {start.dp.shape[0]} parameters for a layout "
                               f"of {layout.n}")
        return start
    if start == "nominal":
        return FrameStart(np.zeros(layout.n), None, None, "nominal", None)
    if start != "closed-form":
        raise ProblemError(f"start {start!r}: expected one of {', '.join(START_CHOICES)}")
    return frame_start(layout, measurements, measure)


def start_variables(problem) -> np.ndarray:
    """Variables ``x0`` ``(n_x,)`` of ``problem`` for its start errors ``problem.frame_start.dp``.

    Where the variables omit or constrain redundant parameters (``reduced``, default
    ``constrained``), a start error on a redundant parameter is moved onto the kept parameters
    through the analysis' combinations (``kept~ = kept + C dropped``, the same first-order
    effect on the measurements); user constraints are met by projection onto their null space,
    and bounds by clipping.
    """
    dp0 = np.asarray(problem.frame_start.dp, dtype=float)
    if not np.any(dp0):
        return np.zeros(problem.n_x)
    layout, f = problem.layout, problem.formulation
    if f.kind in ("reduced", "constrained") and f.constraints is None:
        an = problem.analysis
        moved = np.zeros(layout.n)
        moved[layout.indices(an.kept)] = an.combination @ dp0
        dp0 = moved
    x0 = problem.from_full(dp0)
    if problem.has_constraints:
        N = problem.nullspace
        x0 = N @ (N.T @ x0)
    return np.clip(x0, problem.lower, problem.upper)
