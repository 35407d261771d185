"""Several measurement sessions in one fit: one base (and tool) frame per session, one robot.

A campaign block may say ``session: <name>`` (letters, digits, ``_``); a block without one is in
the **first** session (the first name the file gives, ``default`` when it names none). Sessions
are ordered by first use. All sessions share the robot's errors; each session has its own
measurement frame (base) and, when the tool frame is calibrated, its own tool frame:

* the first session uses the layout's ``base_*`` / ``tool_*`` (docs/spec.md section 2; the calibrated
  robot file holds them);
* every further session ``s`` has ``session_<s>_<name>`` for each ``base_*`` / ``tool_*`` name
  of the layout (``session_B_base_x ... session_B_base_yaw``, ``session_B_tool_x ...``), in the
  same convention: the error with respect to the robot file's frame, in the file's units.

Model (block ``b`` of session ``s(b)``; ``E_s`` reads the session's frame entries)::

    z = [dp (n,) | nu (n_nu,) | f_2 ... f_S]      f_s: frame errors of session s (k each)
    r_b,i = w_b,i * r_type(T(q_i, p0 + E dp_s(b)), nu_b, y_i),   dp_s = dp with its frame
                                                                  entries replaced by f_s

so a session's block is evaluated by the same per-observation CasADi function as any block (the
session only changes which entries of ``z`` feed the layout's frame columns: the Jacobian
columns of ``f_s`` are the block's ``base_*`` / ``tool_*`` columns).

Each session's frames start in closed form on its own position and pose rows
(:func:`optcal.problem.frame_start.frame_start`: rigid registration for positions, ``AX = YB``
for poses), the robot at nominal. A session must have a frame to find: with several sessions,
a session whose blocks are only pivots, planes and distances has none (they see the tool only
relative to their unknown points and planes), and a position-only session needs at least
three non-collinear points; both are bad input (:class:`~optcal.errors.ProblemError`).

**Joint side.** ``joint_side: motor | link`` on a session's blocks (default ``motor``; every block
of a session says the same) tells what its joint readings are: ``motor``, an encoder before the
joint's elasticity, or ``link``, one after it, which already reads the deflected angle. A
link-side session's blocks are evaluated with the compliances at 0, so only motor-side data
determine them. The two sides are two encoders with two zeros: when sessions of both sides are
fitted together, the sessions of the side the first session does not read get their own joint
offsets, ``<side>_<joint>.offset``, one set shared by every session of that side; the geometry is
shared by all (:mod:`optcal.measures.joint_sides`).

The frame change of session ``s`` relative to the first is the motion of the measurement frame
seen from the robot, ``C_s = B_1 B_s^-1`` (translation: the distance between the two frames'
origins; rotation: the angle of ``R_1 R_s^T``), and ``X_1^-1 X_s`` for the tool. Both are
invariant under the gauges every session's frame absorbs alike (a joint 1 offset or length moves
every ``B_s`` to ``B_s G``, the last joint's lengths every ``X_s`` to ``H X_s``), so they are
measured even where the frames themselves are not; a part of a frame a gauge holds in either
session (a tool's rotation seen by position data only) has no change (None).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..data.measurements import MeasurementSet
from ..errors import ProblemError, where
from ..transforms import frame_matrix, matrix_to_rpy, rotation_angle
from ..model.kinematic_params import FRAME_FIELDS, kinematic_slices, offset_names
from ..problem.frame_start import frame_start
from .campaign import _block_where
from .joint_sides import session_sides, side_offset_parameter

DEFAULT_SESSION = "default"
WORLD_TYPES = ("position", "pose", "markers")
"""Block types whose readings are coordinates in the session's measurement frame."""
COLLINEAR_RTOL = 1e-6
"""Points whose second singular value (centred) is below this times the first are collinear."""


def session_names(campaign) -> list[str]:
    """The campaign's sessions in first-use order (``['default']`` when no block names one)."""
    named = [b.spec["session"] for b in campaign.blocks if "session" in b.spec]
    out = []
    for s in named:
        if s not in out:
            out.append(s)
    return out or [DEFAULT_SESSION]


def frame_parameter(session: str, name: str) -> str:
    """Name of session ``session``'s copy of the layout's frame parameter ``name`` (``base_x``)."""
    return f"session_{session}_{name}"


def is_session_frame(name: str) -> bool:
    return name.startswith("session_") and ("_base_" in name or "_tool_" in name)


@dataclass(frozen=True)
class FrameSet:
    """One frame of one session, as the gauge analysis moves it.

    Attributes
    ----------
    session : str or None
        The session (None when the campaign has one).
    kind : {'base', 'tool'}
    index : list of int
        Entries of ``z`` of ``<kind>_x ... <kind>_yaw`` in that session, ``(6,)``.
    columns : list of int
        Their kinematic-vector columns, ``(6,)``.
    entities : frozenset or None
        Entity keys only this session's blocks use (None: every entity).
    """

    session: str | None
    kind: str
    index: list
    columns: list
    entities: frozenset | None

    @property
    def label(self) -> str:
        return "" if self.session is None else f"session {self.session}: "


@dataclass(frozen=True)
class Sessions:
    """The sessions of a campaign for one layout (see the module docstring).

    Attributes
    ----------
    names : tuple of str
        Sessions, first-use order, ``(S,)``.
    of_block : tuple of int
        Session of each block, ``(n_blocks,)``.
    extra_names : tuple of str
        Frame parameters of sessions 2..S, in ``z`` order, ``(k (S - 1),)``.
    extra_angle : ndarray of bool
        True for their angles, ``(k (S - 1),)``.
    columns : tuple of ndarray
        Per session: the entry of ``z`` each layout entry reads in that session, ``(n,)`` each.
    named : bool
        Whether any block names a session (then identify's JSON has ``sessions``).
    sides : tuple of str
        Joint side of each session, ``'motor'`` or ``'link'``, ``(S,)``.
    """

    names: tuple
    of_block: tuple
    extra_names: tuple
    extra_angle: np.ndarray
    columns: tuple
    named: bool
    sides: tuple = ()

    @property
    def several(self) -> bool:
        return len(self.names) > 1

    def blocks_of(self, campaign, s: int) -> list:
        return [b for b, k in zip(campaign.blocks, self.of_block) if k == s]


def block_where(campaign, block, fieldname: str = "session") -> str:
    """Where a session message points: the campaign block's field, or the block's file."""
    if campaign.kind != "campaign file":
        return where(campaign.kind, block.source)
    return _block_where(campaign.path, block.index, block.type.name, fieldname)


def plan_sessions(layout, campaign, first_column: int) -> Sessions:
    """The sessions of ``campaign`` for ``layout``; further sessions' frame entries start at
    ``first_column`` of ``z``.

    Raises
    ------
    ProblemError
        Several sessions without a calibrated base; a session without a frame to find.
    """
    names = session_names(campaign)
    first = names[0]
    of_block = tuple(names.index(b.spec.get("session", first)) for b in campaign.blocks)
    sides = session_sides(campaign, names, of_block, block_where)
    frame_idx = [i for i, n in enumerate(layout.names) if n.startswith(("base_", "tool_"))]
    offsets = set(offset_names(layout.robot))
    offset_idx = [i for i, n in enumerate(layout.names) if n in offsets]
    columns, extra, angle, k = [np.arange(layout.n)], [], [], first_column
    side_cols = {}  # the other joint side's offsets: one copy, shared by its sessions
    for s, side in zip(names[1:], sides[1:]):
        col = np.arange(layout.n)
        for i in frame_idx:
            col[i] = k
            extra.append(frame_parameter(s, layout.names[i]))
            angle.append(bool(layout.angle_mask[i]))
            k += 1
        if side != sides[0]:
            if side not in side_cols:
                side_cols[side] = {}
                for i in offset_idx:
                    side_cols[side][i] = k
                    extra.append(side_offset_parameter(side, layout.names[i]))
                    angle.append(bool(layout.angle_mask[i]))
                    k += 1
            for i, c in side_cols[side].items():
                col[i] = c
        columns.append(col)
    plan = Sessions(tuple(names), of_block, tuple(extra), np.array(angle, dtype=bool), tuple(columns),
                    any("session" in b.spec for b in campaign.blocks), sides)
    if plan.several:
        _check_sessions(layout, campaign, plan)
    return plan


def _check_sessions(layout, campaign, plan) -> None:
    if not layout.calibrates_base:
        b = campaign.blocks[0]
        raise ProblemError(f"{block_where(campaign, b)}: {len(plan.names)} sessions "
                           f"({', '.join(plan.names)}) need the base frame calibrated (--base): each "
                           f"session has its own measurement frame")
    for s, name in enumerate(plan.names):
        blocks = plan.blocks_of(campaign, s)
        if not any(b.type.name in WORLD_TYPES for b in blocks):
            kinds = ", ".join(sorted({b.type.name for b in blocks}))
            raise ProblemError(f"{block_where(campaign, blocks[0])}: session '{name}' has no frame to find: its "
                               f"{kinds} blocks see the tool only relative to their unknown points and planes "
                               f"(a session needs a position, pose or markers block)")
        if any(b.type.sees_orientation for b in blocks):
            continue
        P = np.vstack([b.Y[np.all(b.weights[:, :3] > 0, axis=1), :3] for b in blocks])
        sv = np.linalg.svd(P - P.mean(axis=0), compute_uv=False) if len(P) else np.zeros(0)
        if len(P) < 3 or not sv[1] > COLLINEAR_RTOL * max(sv[0], 1e-300):
            what = f"{len(P)} point{'s' if len(P) != 1 else ''}" + (", all on one line" if len(P) >= 3 else "")
            raise ProblemError(f"{block_where(campaign, blocks[0])}: session '{name}' has {what}: its base frame "
                               f"cannot be found (a position session needs at least 3 non-collinear points)")


def frame_sets(problem) -> list[FrameSet]:
    """Every session's base and tool frame (those whose six entries are all in the layout)."""
    layout, plan, campaign = problem.layout, problem.sessions, problem.campaign
    out = []
    for s, name in enumerate(plan.names):
        if plan.several:
            own = {k for b in plan.blocks_of(campaign, s) for k in b.entities}
            other = {k for b, t in zip(campaign.blocks, plan.of_block) if t != s for k in b.entities}
            ents = frozenset(own - other)
        else:
            ents = None
        for kind in ("base", "tool"):
            want = [f"{kind}_{f}" for f in FRAME_FIELDS]
            if not all(n in layout.names for n in want):
                continue
            li = [layout.names.index(n) for n in want]
            out.append(FrameSet(name if plan.several else None, kind, [int(plan.columns[s][i]) for i in li],
                                [layout.columns[i] for i in li], ents))
    return out


def start_frames(problem, z) -> list:
    """Write each session's closed-form start frames into ``z`` ``(n_full,)``; returns the
    :class:`~optcal.problem.frame_start.FrameStart` of each session (None: no position or pose
    rows, the session starts at the robot file's frames)."""
    layout, plan = problem.layout, problem.sessions
    frame_idx = np.flatnonzero(layout.frame_mask)
    starts = []
    for s in range(len(plan.names)):
        blocks = [b for b in plan.blocks_of(problem.campaign, s) if b.type.tool_reading]
        if not blocks or not frame_idx.size:
            starts.append(None)
            continue
        pose = all(b.type.has_rotation for b in blocks)
        kind = next(b.type for b in blocks if b.type.has_rotation == pose)  # a pose type if every block is one
        Q, P, R = [], [], []
        for b in blocks:
            seen = np.all(b.weights > 0, axis=1) if pose else np.all(b.weights[:, :3] > 0, axis=1)
            Q.append(b.Q[seen])
            P.append(b.Y[seen, :3])
            if pose:
                R.append(b.Y[seen, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1))
        ms = MeasurementSet(np.vstack(Q), np.vstack(P), np.vstack(R) if pose else None,
                            source=f"session {plan.names[s]}")
        fs = frame_start(layout, ms, kind.name)
        z[plan.columns[s][frame_idx]] = fs.dp[frame_idx]
        starts.append(fs if fs.method != "nominal" else None)
    return starts


def session_kinematic(problem, z, s: int) -> np.ndarray:
    """Kinematic vector ``p`` ``(n_kin,)`` of session ``s`` at ``z``."""
    return problem.layout.expand(z[problem.sessions.columns[s]])


def session_frames(problem, z, s: int):
    """``(B, X)`` ``(4, 4)`` each: session ``s``'s base and tool frames at ``z`` (internal units)."""
    p = session_kinematic(problem, z, s)
    sl = kinematic_slices(problem.robot)
    b, t = p[sl.base], p[sl.tool]
    return frame_matrix(b[:3], b[3:]), frame_matrix(t[:3], t[3:])


def _frame_json(T, robot) -> dict:
    return {"xyz": [float(v) for v in T[:3, 3]],
            "rpy": [float(v) * robot.angle_factor for v in matrix_to_rpy(T[:3, :3])]}


def _errors(problem, raw, s) -> tuple[np.ndarray, np.ndarray]:
    """Position error norms (length unit) and rotation error angles (rad) of session ``s``."""
    pos, rot = [], []
    for b, r, t in zip(problem.campaign.blocks, raw, problem.sessions.of_block):
        if t != s or b.type.name not in WORLD_TYPES:
            continue
        seen = b.weights > 0
        if b.type.has_rotation:
            ok = seen[:, :3].all(axis=1)
            pos.append(np.linalg.norm(r[ok, :3], axis=1))
            rot.append(np.linalg.norm(r[seen[:, 3:].all(axis=1), 3:6], axis=1))
        else:
            triples, ok = r.reshape(len(r), -1, 3), seen.reshape(len(r), -1, 3).all(axis=2)
            pos.append(np.linalg.norm(triples, axis=2)[ok])
    cat = lambda xs: np.concatenate(xs) if xs else np.zeros(0)  # noqa: E731
    return cat(pos), cat(rot)


def _stats(e, factor=1.0) -> dict | None:
    if not e.size:
        return None
    return {"rms": float(np.sqrt(np.mean(e ** 2))) * factor, "max": float(np.max(e)) * factor, "n": int(e.size)}


def session_report(problem, x) -> list[dict]:
    """JSON ``sessions``: per session its name, blocks, files, frames (robot file units), residual
    statistics and the frame change relative to the first session."""
    z = problem.full(x)
    robot, plan = problem.robot, problem.sessions
    raw = problem.raw_residuals(x)
    B1, X1 = session_frames(problem, z, 0)
    held = set(problem.gauges.redundant)
    layout = problem.layout
    out = []
    for s, name in enumerate(plan.names):
        B, X = session_frames(problem, z, s)
        blocks = plan.blocks_of(problem.campaign, s)
        pos, rot = _errors(problem, raw, s)
        frames = {"base": _frame_json(B, robot), "tool": None}
        change = {"base": _change(B1 @ np.linalg.inv(B), _seen(problem, "base", (0, s), held), robot)}
        if layout.calibrates_tool:
            frames["tool"] = _frame_json(X, robot)
            change["tool"] = _change(np.linalg.inv(X1) @ X, _seen(problem, "tool", (0, s), held), robot)
        names = [problem.names[c] for c in plan.columns[s][layout.frame_mask]]
        own = [i for i in np.flatnonzero(~layout.frame_mask) if plan.columns[s][i] != i]  # the side's offsets
        out.append({"name": name, "blocks": [b.index + 1 for b in blocks],
                    "files": sorted({b.source for b in blocks}), "rows": int(sum(b.n_obs for b in blocks)),
                    "parameters": names, "held": [n for n in names if n in held], "frames": frames,
                    "residual": {"position": _stats(pos), "rotation": _stats(rot, robot.angle_factor)},
                    "change": change, "joint_side": plan.sides[s],
                    "joint_offsets": {problem.names[plan.columns[s][i]]: float(z[plan.columns[s][i]] * f)
                                      for i, f in zip(own, layout.file_factors()[own])}})
    return out


def _seen(problem, kind, sessions, held) -> tuple[bool, bool]:
    """Whether the translation and the rotation of frame ``kind`` are fitted (not held at their
    start by a gauge) in every one of ``sessions``."""
    layout, plan = problem.layout, problem.sessions
    out = []
    for fields in (FRAME_FIELDS[:3], FRAME_FIELDS[3:]):
        idx = [layout.names.index(f"{kind}_{f}") for f in fields if f"{kind}_{f}" in layout.names]
        out.append(all(problem.names[plan.columns[s][i]] not in held for s in sessions for i in idx))
    return out[0], out[1]


def _change(C, seen, robot) -> dict:
    """``{"translation", "rotation"}`` of the change ``C`` ``(4, 4)`` (None where a gauge holds
    that part of a frame: it is not measured), robot file units."""
    return {"translation": float(np.linalg.norm(C[:3, 3])) if seen[0] else None,
            "rotation": float(rotation_angle(np.eye(3), C[:3, :3])) * robot.angle_factor if seen[1] else None}
