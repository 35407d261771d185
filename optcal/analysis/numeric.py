"""Numeric identifiability: rank, identifiable (base) parameters and their combinations.

The identification Jacobian (paper eq. 35) is stacked over ``M`` poses,

    ``J = [J(q_1); ...; J(q_M)]``, shape ``(M * rows, n)``, rows = 3 (position) or 6 (pose),

and scaled (:func:`optcal.kinematics.scaled_jacobian`): length columns by 1, angle columns by
``1/L`` and rotation rows by ``L``, with ``L`` the robot's characteristic length
(:meth:`optcal.model.Robot.characteristic_length`). Every entry of the scaled Jacobian is then
"length of the tool-point motion per length-equivalent parameter error", so singular values of
length and angle columns can be compared with one tolerance.

Rank
    ``rank = #{s_k > tol}`` with ``s`` the singular values of the scaled Jacobian and
    ``tol = rtol * s_max``, ``rtol = 1e-9`` by default (:data:`DEFAULT_RTOL`). On the paper robot
    the redundant singular values are below 1e-15 relative and the smallest identifiable ones
    ~1e-2 relative, so the decision has six to seven orders of magnitude of margin on each side;
    :attr:`Identifiability.gap` (``s[rank-1] / s[rank]``) reports that margin. scipy's pivoted
    QR (``scipy.linalg.qr(..., pivoting=True)``) gives a second rank, ``#{|R_kk| > rtol |R_00|}``;
    a disagreement is reported in the notes.

Identifiable parameters (the preference)
    The columns are visited in a fixed *preference order* and a column is kept when it is
    independent of the columns already kept (greedy basis selection: the rank of the kept
    columns plus the candidate, by SVD with the same ``tol``, grows by one). Default order
    (:func:`optcal.analysis.basis.preference_order`):

    1. tool frame parameters (``tool_x ... tool_yaw``),
    2. base frame parameters (``base_x ... base_yaw``),
    3. joints from the last to the first; within one joint ``a, alpha, beta, d, theta`` (DH) or
       ``x, y, z, roll, pitch, yaw, offset`` (joint origins: the origin before its joint offset).

    So a frame keeps what it shares with a joint: the measurement and tool frames are unknown
    anyway, and the joint parameters stay near the robot's nominal geometry (DH joint 1's
    ``d1, theta1`` are redundant with ``base_z, base_yaw``; MDH joint 1's ``a, alpha, d, theta``
    with the base; the last joint's ``d, theta`` with the tool). Between joints the later joint
    keeps the parameter and the earlier one is declared redundant (the paper's choice: ``d2`` is
    redundant with ``d3``, eq. 27, 42), and a joint's ``a``/``alpha`` absorb its ``d``/``theta``
    (``a5~ = a5 + d6 theta5``, ``alpha5~ = alpha5 - d5/d6``, eq. 42). ``prefer`` (``--keep``)
    puts named parameters first.
    The greedy run is done on the ``n x n`` triangular factor ``R`` of the reordered scaled
    Jacobian (``J P = Q R``, unpivoted QR keeps every inner product of the columns), so each
    test is an SVD of a matrix with at most ``n`` rows.

Combinations
    With ``K`` the kept and ``D`` the dropped columns, ``J_D = J_K C`` (least squares, exact up to
    round-off), so ``J dp = J_K (dp_K + C dp_D)``: the identifiable value of kept parameter ``k``
    is ``dp_k + sum_d C[k, d] dp_d`` (:attr:`Identifiability.combination`), and the null space
    is spanned by the columns ``dp_D = e_d, dp_K = -C[:, d]`` (:attr:`Identifiability.null_space`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .. import linalg
from ..blockqr import BlockQR
from ..checks import integer, names, option
from ..errors import ProblemError, where
from ..kinematics import MEASURES, kinematics_for, rows_per_pose, scaled_jacobian
from ..kinematics.sampling import spread_poses, uniform_poses
from ..model.layout import ParameterLayout
from .basis import file_unit_combinations, select_basis

DEFAULT_RTOL = 1e-9
"""Default relative rank tolerance: singular values below ``DEFAULT_RTOL * s_max`` are zero."""

@dataclass(frozen=True, eq=False)
class Identifiability:
    """Result of :func:`identifiability`.

    Attributes
    ----------
    layout : ParameterLayout
        The parameters analysed, shape ``(n,)``.
    measure : {'position', 'pose'}
    rank : int
        Numeric rank of the scaled identification Jacobian.
    kept : tuple of str
        Identifiable (base) parameters, layout order, ``len(kept) == rank``.
    dropped : tuple of str
        Redundant parameters, layout order.
    singular_values : ndarray, shape ``(n,)``
        Of the scaled Jacobian, descending.
    tol : float
        Absolute rank tolerance, ``rtol * singular_values[0]``.
    rtol : float
        Relative rank tolerance used.
    gap : float
        ``s[rank-1] / s[rank]`` (``inf`` when ``rank == n``): margin of the rank decision.
    condition_number : float
        ``s_max / s_min`` of the scaled kept columns.
    combination : ndarray, shape ``(len(kept), n)``
        Internal units: the identifiable value of ``kept[k]`` is ``combination[k] @ dp``; row
        ``k`` has 1.0 in ``kept[k]``'s column and 0 in the other kept columns.
    null_space : ndarray, shape ``(n, n - rank)``
        Internal units, column ``j`` is 1.0 at ``dropped[j]`` and ``-combination[:, dropped[j]]``
        at the kept parameters: ``J @ null_space ~ 0``.
    reduced_layout : ParameterLayout
        ``layout.subset(kept)``.
    n_poses : int
        Number of poses in the Jacobian.
    qr_rank : int
        Rank from scipy's pivoted QR with the same relative tolerance (a check).
    zero_columns : tuple of str
        Parameters with no effect at all on the measurement (scaled column norm <= tol);
        they are redundant.
    notes : tuple of str
        Zero columns, joints that do not move in the poses, disagreements of the checks.
    """

    layout: ParameterLayout
    measure: str
    rank: int
    kept: tuple[str, ...]
    dropped: tuple[str, ...]
    singular_values: np.ndarray
    tol: float
    rtol: float
    gap: float
    condition_number: float
    combination: np.ndarray
    null_space: np.ndarray
    reduced_layout: ParameterLayout
    n_poses: int
    qr_rank: int
    zero_columns: tuple[str, ...] = field(default=())
    notes: tuple[str, ...] = field(default=())

    @property
    def n(self) -> int:
        return self.layout.n

    def combinations_file_units(self) -> dict[str, dict[str, float]]:
        """Combinations of the kept parameters that absorb dropped ones, in the robot file's units.

        See :func:`optcal.analysis.basis.file_unit_combinations` (paper eq. 42: ``a5: {a5: 1.0, theta5: 85*pi/180}``
        in a deg file).
        """
        return file_unit_combinations(self.layout, self.kept, self.dropped, self.combination)


def _where(robot, **kw) -> str:
    """Message prefix naming the robot file (or the robot when it has no file)."""
    if robot.source:
        return where("robot file", robot.source, **kw)
    return where(f"robot '{robot.name}'", **kw)


def _check_inputs(layout: ParameterLayout, measure: str, Q) -> None:
    """Raise :class:`ProblemError` for an empty layout, a bad measure or locked joints."""
    robot = layout.robot
    if measure not in MEASURES:
        raise ProblemError(f"measure {measure!r}: expected 'position' or 'pose'")
    if layout.n == 0:
        raise ProblemError(f"{_where(robot)}: every parameter is fixed; "
                           f"there is nothing to analyse (free at least one error parameter)")
    if Q is None:
        for i, (lo, hi) in enumerate(robot.joint_limits(), start=1):
            if not hi > lo:
                unit = robot.angle_unit if robot.joints[i - 1].is_revolute else robot.length_unit
                val = lo * robot.joint_factor(i - 1)
                raise ProblemError(
                    f"{_where(robot, joint=i, field='limits')}: the joint never moves "
                    f"(lo == hi == {val:g} {unit}); its axis cannot be identified, widen the limits "
                    f"or fix its parameters")


GENERIC_POSES = 200
"""Poses of :func:`structural_identifiability` (at least the layout's parameter count)."""


@lru_cache(maxsize=16)
def structural_identifiability(layout: ParameterLayout, measure: str = "position") -> Identifiability:
    """What any well-spread data set determines: :func:`identifiability` of ``layout`` on
    ``max(GENERIC_POSES, layout.n)`` poses spread evenly over the joint limits
    (:func:`optcal.kinematics.sampling.spread_poses`; cached, so a command's checks and
    diagnostics share one analysis)."""
    return identifiability(layout, measure, Q=spread_poses(layout.robot, max(GENERIC_POSES, layout.n)))


def estimated_unknowns(layout: ParameterLayout, measure: str, kind: str) -> tuple[int, str]:
    """``(count, what)``: the unknowns formulation ``kind`` estimates from the data (issue 22 item 5).

    ``regularized`` and ``bounded`` exist for few poses: the prior or the bounds determine the joint
    errors the data do not, so the data must determine the free (unregularized, unbounded) frame
    parameters only (at least one equation). Every other kind estimates the identifiable
    combinations: the rank of the layout on generic poses (:func:`structural_identifiability`:
    poses spread over the limits), not every parameter (31 of 61 on a KUKA iiwa with a tracker).
    """
    if kind in ("regularized", "bounded"):
        frames = int(np.sum(layout.frame_mask))
        return max(frames, 1), (f"free frame parameters ({kind}: the prior or bounds determine the joint "
                                f"errors)")
    rank = structural_identifiability(layout, measure).rank
    return rank, f"identifiable combinations (of {layout.n} parameters)"


def identifiability(layout: ParameterLayout, measure: str = "position", Q=None, n_poses: int = 200,
                    seed=0, rtol: float | None = None, prefer=None, dp=None,
                    few_poses: bool = False) -> Identifiability:
    """Numeric identifiability of the parameters of ``layout`` (see the module docstring).

    Parameters
    ----------
    layout : ParameterLayout
        Parameters under study (free set, base/tool frames).
    measure : {'position', 'pose'}
    Q : array_like, shape ``(M, n_joints)``, optional
        Joint values, internal units. Default ``uniform_poses(layout.robot, n_poses, seed)``.
    n_poses : int
        Number of random poses when ``Q`` is not given (default 200).
    seed : int or numpy.random.Generator
    rtol : float, optional
        Relative rank tolerance (default :data:`DEFAULT_RTOL`).
    prefer : sequence of str, optional
        An explicit preference order (names first in it are kept first); names of the layout
        missing from it follow in the default order (:func:`optcal.analysis.basis.preference_order`).
    dp : array_like, shape ``(n,)``, optional
        Errors at which the Jacobian is linearized (default: the nominal robot); a problem passes
        its closed-form frame start (:mod:`optcal.problem.frame_start`).
    few_poses : bool
        Allow fewer equations than parameters (the rank is then at most ``M * rows``): the analysis
        of a calibration problem, whose formulation decides how many poses it needs
        (:func:`optcal.data.measurements.check_pose_count`).

    Returns
    -------
    Identifiability

    Raises
    ------
    ProblemError
        Empty layout, unknown measure, a joint whose limits do not allow motion (default
        poses), fewer equations than parameters (``M * rows < n``).
    """
    robot = layout.robot
    _check_inputs(layout, measure, Q)
    rtol = DEFAULT_RTOL if rtol is None else float(rtol)
    notes: list[str] = []
    if Q is None:
        Q = uniform_poses(robot, integer(n_poses, f"poses for {_where(robot)}", ProblemError, lo=1), seed)
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    if Q.shape[1] != robot.n_joints:
        raise ProblemError(f"poses for {_where(robot)}: expected {robot.n_joints} joint values "
                           f"per pose, got {Q.shape[1]}")
    rows = rows_per_pose(measure)
    if len(Q) * rows < layout.n and not few_poses:
        raise ProblemError(f"poses for {_where(robot)}: too few poses for the rank: "
                           f"{len(Q)} poses x {rows} {measure} rows = {len(Q) * rows} equations "
                           f"< {layout.n} parameters (use at least {-(-layout.n // rows)} poses)")
    if len(Q) > 1:
        for i in np.flatnonzero(np.ptp(Q, axis=0) == 0.0):
            notes.append(f"joint {i + 1} does not move in the poses: the rank is that of a robot "
                         f"with joint {i + 1} locked")

    Js = scaled_jacobian_factor(layout, measure, Q, dp)

    s = np.linalg.svd(Js, compute_uv=False)
    s_max = float(s[0]) if s.size else 0.0
    if s_max == 0.0:
        raise ProblemError(f"{_where(robot)}: no parameter has any effect on the "
                           f"{measure} measurement (zero Jacobian)")
    tol = rtol * s_max
    rank = int(np.sum(s > tol))
    gap = float("inf") if rank >= len(s) or s[rank] == 0.0 else float(s[rank - 1] / s[rank])

    col_norms = np.linalg.norm(Js, axis=0)
    zero_columns = tuple(nm for nm, cn in zip(layout.names, col_norms) if cn <= tol)
    for name in zero_columns:
        notes.append(f"{name}: no effect on the {measure} measurement (zero Jacobian column), "
                     f"redundant")

    R_piv, _ = linalg.qr(Js, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R_piv))
    qr_rank = int(np.sum(diag > rtol * diag[0]))
    if qr_rank != rank:
        notes.append(f"pivoted QR rank {qr_rank} differs from SVD rank {rank}: the problem is "
                     f"nearly rank deficient at rtol={rtol:g}")

    kept_idx, drop_idx, combination, null_space = select_basis(Js, layout, tol, rank, prefer)
    if len(kept_idx) != rank:
        notes.append(f"greedy selection kept {len(kept_idx)} columns, SVD rank is {rank}")
    sk = np.linalg.svd(Js[:, kept_idx], compute_uv=False) if kept_idx else np.array([1.0])
    cond = float(sk[0] / sk[-1]) if sk[-1] > 0 else float("inf")

    kept = tuple(layout.names[k] for k in kept_idx)
    return Identifiability(
        layout=layout, measure=measure, rank=rank, kept=kept,
        dropped=tuple(layout.names[k] for k in drop_idx), singular_values=s, tol=tol, rtol=rtol,
        gap=gap, condition_number=cond, combination=combination, null_space=null_space,
        reduced_layout=layout.subset(kept), n_poses=len(Q), qr_rank=qr_rank, zero_columns=zero_columns,
        notes=tuple(notes))


FACTOR_ROWS = 20000
"""Above this many Jacobian rows the analysis works on the ``(n, n)`` triangular factor."""
FACTOR_CHUNK = 16384
"""Poses per block when the factor is accumulated."""


def scaled_jacobian_factor(layout: ParameterLayout, measure: str, Q, dp=None) -> np.ndarray:
    """The scaled identification Jacobian ``Js`` ``(M * rows, n)`` of the poses ``Q`` (linearized
    at the errors ``dp``, default nominal), or, above
    :data:`FACTOR_ROWS` rows, its triangular factor ``R`` ``(n, n)`` (``Js = Q R``) accumulated
    over blocks of :data:`FACTOR_CHUNK` poses (:class:`optcal.blockqr.BlockQR`).

    Everything :func:`identifiability` computes from ``Js`` (singular values, column norms,
    pivoted QR, greedy basis, least-squares combinations) depends only on ``Js^T Js = R^T R``, so
    the answers are the same (to round-off) while time stays linear and memory ``O(block)``.

    Raises
    ------
    ProblemError
        A non-finite Jacobian.
    """
    kin = kinematics_for(layout)
    rows = rows_per_pose(measure)

    def block(Qb):
        Js = scaled_jacobian(kin.identification_jacobian(Qb, layout, measure, dp=dp), layout, measure)
        if not np.all(np.isfinite(Js)):
            raise ProblemError(f"{_where(layout.robot)}: the identification Jacobian is not finite")
        return Js

    if len(Q) * rows <= FACTOR_ROWS:
        return block(Q)
    acc = BlockQR(layout.n)
    for a in range(0, len(Q), FACTOR_CHUNK):
        acc.add(block(Q[a:a + FACTOR_CHUNK]))
    return acc.R


def check_keep(layout: ParameterLayout, keep, where_: str = option("--keep")) -> tuple[str, ...]:
    """Validated preference names (``--keep``, ``keep:``): every name must be in ``layout``.

    Raises
    ------
    ProblemError
        ``"<where_>: unknown parameter 'xyz' (known: ...)"`` for the first unknown name
        (:func:`optcal.checks.names`).
    """
    return names(keep, where_, ProblemError, layout.names)
