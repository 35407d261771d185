"""What a campaign cannot see: its gauges, named in words, and the kept (identifiable) entries.

At a linearization point ``z`` ``(n_full,)`` the whitened Jacobian ``J`` ``(n_data, n_full)`` is
column-scaled (angles and plane tilts by ``1/L``) and tested against **candidate gauges**, each
an exact invariance of the campaign's model written as a direction ``v`` of ``z``:

* **length scale**: every length (robot lengths, frame translations, points, plane offsets,
  marker offsets) times ``1 + s``. Every block's residual is homogeneous of degree one in the
  lengths except where the data carry a length (a tracker's coordinates, a known distance or
  plane offset), so ``J v = r`` exactly at any ``z`` when no block carries one (tested as
  ``||J v - r|| <= tol``);
* **base frame absorbed** (base calibrated): a rigid motion ``G`` of the world applied to the base
  frame, the unknown points (``c -> G c``) and planes (``n -> R n``, ``d -> d + n . t``): ``J v = 0``
  exactly unless a block is tied to the world (tracker data, a known plane);
* **tool frame absorbed** (tool calibrated): ``T_tool -> T_tool H`` with marker offsets
  ``m -> H^-1 m``; its rotations are invisible to point data (pivot, plane, position: only the
  tool point is measured), its translations too when markers carry their own offsets.

A candidate's direction ``v`` comes from the transformation by central differences. The
candidates that pass are projected out of ``J`` (so a near-gauge such as the length scale away
from a consistent model is held exactly, :func:`orbit_directions`; none with tracker data), then the identifiable entries are chosen greedily
(:func:`optcal.analysis.basis._greedy_basis`: the nuisance first, then the tool, the base and
the joints from the last, the robot's usual preference). With several measurement sessions
(:mod:`optcal.measures.sessions`) the frame candidates are tested per session (a session's world
motion moves its base and the points and planes only its blocks use), their words start with
``session <name>:``, and a robot redundancy a frame absorbs names every session's frame entries.
Null directions no candidate explains
are the robot's own redundancies and the type-specific gauges (joint 1 offset as a base rotation
about z, a plane offset against the tool length), named from the parameters they move.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import linalg
from ..analysis.basis import _greedy_basis, preference_order
from ..transforms import frame_matrix, matrix_to_rpy
from ..model.kinematic_params import offset_names, parameter_table
from ..measurement_types.plane import normal_of
from .sessions import frame_sets, is_session_frame

STEP = 1e-6
"""Central-difference step of the candidate directions (their error ~1e-12 relative)."""
ORBIT_FLOOR = 1e-10
"""An orbit direction (the residual's own motion) smaller than this times ``||J||`` is round-off of
a consistent model (``r = 0``) and is not projected out."""
GAUGE_TOL = 1e-7
"""A candidate is a gauge when ``||J v|| <= GAUGE_TOL ||J|| ||v||`` (scaled units)."""


@dataclass(frozen=True)
class Gauge:
    """A named gauge: ``words`` and its directions ``vectors`` ``(n_full, k)`` (internal units)."""

    words: str
    vectors: np.ndarray
    robot_only: bool = False  # a redundancy of the robot's own parameters (reported as today)


@dataclass(frozen=True)
class Gauges:
    """The campaign's gauges and identifiable entries (see the module docstring)."""

    named: tuple
    kept: np.ndarray
    dropped: np.ndarray
    rank: int
    names: tuple

    @property
    def words(self) -> list[str]:
        """The campaign's gauges in words (robot-only redundancies excluded)."""
        return [g.words for g in self.named if not g.robot_only]

    @property
    def robot_redundancies(self) -> list[str]:
        """Redundancies among the robot's own parameters, in words."""
        return [g.words for g in self.named if g.robot_only]

    @property
    def redundant(self) -> list[str]:
        return [self.names[k] for k in self.dropped]

    @property
    def vectors(self) -> np.ndarray:
        """Every gauge direction, ``(n_full, k_total)``."""
        vs = [g.vectors for g in self.named]
        return np.hstack(vs) if vs else np.zeros((len(self.names), 0))


def _twist(xi) -> np.ndarray:
    import scipy.linalg  # 0.2 s of import: only when candidate gauges are built

    A = np.zeros((4, 4))
    w, t = xi[:3], xi[3:]
    A[:3, :3] = [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
    A[:3, 3] = t
    return scipy.linalg.expm(A)


def _set_frame(problem, z, idx, cols, T):
    """Write frame ``T`` ``(4, 4)`` into the errors ``z[idx]`` of kinematic columns ``cols``."""
    z[idx] = np.concatenate([T[:3, 3], matrix_to_rpy(T[:3, :3])]) - problem._p0[cols]


def _frame_of(problem, z, idx, cols):
    v = problem._p0[cols] + z[idx]
    return frame_matrix(v[:3], v[3:])


def _world_motion(problem, z, G, fs):
    """``z`` with the world of frame set ``fs`` moved by ``G``: its base frame, points and planes
    (markers stay)."""
    out = z.copy()
    idx, cols = fs.index, fs.columns
    _set_frame(problem, out, idx, cols, G @ _frame_of(problem, z, idx, cols))
    R, t = G[:3, :3], G[:3, 3]
    for key, ent in problem.campaign.entities.items():
        if fs.entities is not None and key not in fs.entities:
            continue
        c = problem.entity_columns[key]
        if ent.kind == "point":
            out[c] = R @ z[c] + t
        elif ent.kind == "plane":
            n = R @ normal_of(z[c], ent.frame)
            n0, u, v = ent.frame.reshape(3, 3)
            out[c] = [n @ u / (n @ n0), n @ v / (n @ n0), z[c][2] + n @ t]
    return out


def _tool_motion(problem, z, H, fs):
    """``z`` with the tool frame of ``fs`` moved by ``H`` (``T_tool H``) and marker offsets ``H^-1 m``."""
    out = z.copy()
    idx, cols = fs.index, fs.columns
    _set_frame(problem, out, idx, cols, _frame_of(problem, z, idx, cols) @ H)
    Hi = np.linalg.inv(H)
    for key, ent in problem.campaign.entities.items():
        if ent.kind == "marker" and (fs.entities is None or key in fs.entities):
            c = problem.entity_columns[key]
            out[c] = Hi[:3, :3] @ z[c] + Hi[:3, 3]
    return out


def _direction(move, z, k) -> np.ndarray:
    xi = np.zeros(6)
    xi[k] = STEP
    return (move(z, _twist(xi)) - move(z, _twist(-xi))) / (2 * STEP)


def _scale_direction(problem, z) -> np.ndarray:
    """Every length's full value (robot lengths, frame translations, nuisance lengths), ``(n_full,)``."""
    layout = problem.layout
    p = problem._p0[list(layout.columns)] + z[: layout.n]
    v = np.where(layout.angle_mask, 0.0, p)
    nu = z[layout.n:].copy()
    for key, ent in problem.campaign.entities.items():
        c = problem.entity_columns[key] - layout.n
        nu[c] = np.where(ent.angle, 0.0, nu[c])
    out = np.concatenate([v, nu])
    for cols in problem.sessions.columns[1:]:  # further sessions' frames: their full lengths
        f = np.flatnonzero(layout.frame_mask)
        out[cols[f]] = np.where(layout.angle_mask[f], 0.0, v[f] - z[f] + z[cols[f]])
    return out


AXES = ("x", "y", "z")


def orbit_directions(problem, r) -> np.ndarray:
    """How the whitened residual ``r`` ``(n_data,)`` moves along the gauge orbits, ``(n_data, 4)``:
    ``r`` itself (the length scale: ``r -> (1 + s) r``) and ``omega x r`` on every point triple
    of the blocks whose rows are points in the base frame (a type's ``point_rows``) for the
    three axes (a rotation of the world: ``||r||`` is unchanged); scalar rows (plane, distance)
    are invariant under rotations.

    A campaign with a tracker reading (a type's ``tool_reading``: position, pose) has no orbit
    (all zero): its data are tied to the world and carry a length, so neither the length scale
    nor a world rotation is an invariance, and projecting ``r`` and ``omega x r`` out of ``J``
    would only remove information (up to four of the rank: 2 of 6 for 2 positions)."""
    out = np.zeros((len(r), 4))
    if any(b.type.tool_reading for b in problem.campaign.blocks):
        return out
    out[:, 0] = r
    a = 0
    for b, rows in zip(problem.campaign.blocks, problem.block_rows):
        if b.type.point_rows:
            R = r[a:a + rows].reshape(-1, 3)
            for k in range(3):
                out[a:a + rows, k + 1] = np.cross(np.eye(3)[k], R).reshape(-1)
        a += rows
    return out


def _candidates(problem, z, Js, s):
    """``[(words, vectors (n_full, k))]`` of the candidate gauges that pass (``Js``: the scaled
    Jacobian with the orbit directions projected out)."""
    norm = max(np.linalg.norm(Js, 2), 1e-300)

    def null(v):
        vs = v / s
        return np.linalg.norm(Js @ vs) <= GAUGE_TOL * norm * np.linalg.norm(vs)

    out = []
    v = _scale_direction(problem, z)
    if null(v):
        out.append(("length scale: no distance, tracker or known-plane block carries a length", v[:, None]))
    kinds = {e.kind for e in problem.campaign.entities.values()}
    for fs in frame_sets(problem):
        move = _world_motion if fs.kind == "base" else _tool_motion
        parts, vecs = [], []
        for k in range(6):
            v = _direction(lambda zz, G: move(problem, zz, G, fs), z, k)
            if null(v):
                parts.append(f"rotation about {AXES[k]}" if k < 3 else f"translation {AXES[k - 3]}")
                vecs.append(v)
        if not vecs:
            continue
        if fs.kind == "base":
            what = " and ".join(w for k, w in (("point", "points"), ("plane", "planes")) if k in kinds) or "nothing"
            words = f"base frame: absorbed by the unknown {what}"
        else:
            words = "tool frame: " + ("absorbed by the marker offsets" if "marker" in kinds
                                      else "only the tool point is measured (no pose or markers block)")
        out.append((f"{fs.label}{words} ({', '.join(parts)})", np.array(vecs).T))
    return out


def _preference(problem) -> list[int]:
    n = problem.layout.n
    return list(range(n, problem.n_full)) + preference_order(problem.layout)


def _describe(problem, w, d, Js) -> str:
    """Words for a null direction ``w`` (scaled) not explained by a candidate, dropped entry ``d``."""
    names = problem.names
    big = [names[i] for i in np.argsort(-np.abs(w)) if abs(w[i]) >= 0.2 * np.max(np.abs(w))]
    offsets = offset_names(problem.robot)
    first = offsets[0] if offsets else None
    world = any(n.startswith(("base_", "point_", "plane_")) or (is_session_frame(n) and "_base_" in n) for n in big)
    tail = " (absorbed by the unknown points)" if any(n.startswith("point_") for n in big) else ""
    if problem.sessions.several:
        frames = [n for n in big if n.startswith("base_") or (is_session_frame(n) and "_base_" in n)]
        tail += f" in every session ({', '.join(frames)})" if frames else ""
    if first in big and world:
        motion = "translation along its axis" if problem.robot.joints[0].type == "prismatic" else "rotation about z"
        return f"joint 1 offset: a base {motion}{tail} ({first})"
    table = parameter_table(problem.robot)
    if table.get(names[d], (None, 0))[:2] == ("d", 1) and world:
        return f"joint 1 d: a base translation along z{tail} ({names[d]})"
    if names[d] in problem.layout.names and problem.layout.joint_of[problem.layout.index(names[d])] == 1 and world:
        what = "unknown points" if any(n.startswith("point_") for n in big) else (
            "unknown planes" if any(n.startswith("plane_") for n in big) else "base frame")
        return f"{names[d]}: the joint 1 origin moves like the base frame (absorbed by the {what})"
    planes = [n for n in big if n.startswith("plane_") and n.endswith("_offset")]
    tools = [n for n in big if n.startswith("tool_")]
    if planes and tools:
        return f"plane offset vs tool length ({', '.join(planes + tools)})"
    partners = [n for n in big if n != names[d]][:4]
    if partners:
        return f"{names[d]}: redundant with {', '.join(partners)}"
    if np.linalg.norm(Js[:, d]) <= 1e-9 * max(np.linalg.norm(Js), 1e-300):
        return f"{names[d]}: no row depends on it"
    return f"{names[d]}: redundant with a combination of the others"


def _add_gauge(named, gauge) -> list:
    """``named`` with ``gauge``: a direction whose words an earlier gauge has joins it (one entry
    per wording, e.g. one "plane offset vs tool length" however many null directions it spans)."""
    for k, g in enumerate(named):
        if g.words == gauge.words and g.robot_only == gauge.robot_only:
            return named[:k] + [Gauge(g.words, np.hstack([g.vectors, gauge.vectors]), g.robot_only)] + named[k + 1:]
    return named + [gauge]


def campaign_gauges(problem, z, rtol: float = 1e-9) -> Gauges:
    """The gauges and kept entries of ``problem`` linearized at ``z`` (see the module docstring)."""
    r, J = problem.full_residual_and_jacobian(z)
    s = problem.full_column_scales
    Js = J * s
    top = float(np.linalg.norm(Js, 2)) if Js.size else 0.0
    O = orbit_directions(problem, r)
    O = O[:, np.linalg.norm(O, axis=0) > ORBIT_FLOOR * max(top, 1e-300)]  # a zero residual moves nowhere
    U = linalg.orth(O) if O.shape[1] else O
    if U.shape[1]:
        Js = Js - U @ (U.T @ Js)  # the residual's own motions along the orbits are no information
    named = [Gauge(words, V) for words, V in _candidates(problem, z, Js, s)]
    Vs = np.hstack([g.vectors / s[:, None] for g in named]) if named else np.zeros((len(s), 0))
    Qv = linalg.orth(Vs) if Vs.shape[1] else Vs
    Js_eff = Js - (Js @ Qv) @ Qv.T if Qv.shape[1] else Js
    sv = np.linalg.svd(Js_eff, compute_uv=False) if Js_eff.size else np.zeros(0)
    tol = rtol * (top if top > 0 else 1.0)  # relative to the Jacobian before any projection
    rank = int(np.sum(sv > tol))
    kept = sorted(_greedy_basis(Js_eff, _preference(problem), tol, rank))
    dropped = [k for k in range(problem.n_full) if k not in set(kept)]
    if dropped:
        C = np.linalg.lstsq(Js_eff[:, kept], Js_eff[:, dropped], rcond=None)[0] if kept else np.zeros((0, len(dropped)))
        N = np.zeros((problem.n_full, len(dropped)))
        N[dropped, np.arange(len(dropped))] = 1.0
        N[kept] = -C
        R = N - Qv @ (Qv.T @ N) if Qv.shape[1] else N  # what the candidates leave unexplained
        extra = problem.n_full - rank - Qv.shape[1]
        done = np.zeros((problem.n_full, 0))
        for j in np.argsort(-np.linalg.norm(R, axis=0)):
            if done.shape[1] >= extra:
                break
            w = R[:, j] - (done @ (done.T @ R[:, j]) if done.shape[1] else 0.0)
            if np.linalg.norm(w) <= 1e-6 * max(np.linalg.norm(N[:, j]), 1e-300):
                continue
            w = w / np.linalg.norm(w)
            done = np.hstack([done, w[:, None]])
            u = R[:, j]  # named from its own null vector (before the orthogonalization)
            big = [problem.names[i] for i in np.flatnonzero(np.abs(u) >= 0.2 * np.max(np.abs(u)))]
            words = _describe(problem, u, dropped[j], Js_eff)
            robot_only = (all(n in problem.layout.names or is_session_frame(n) for n in big)
                          and not words.startswith("joint 1"))
            named = _add_gauge(named, Gauge(words, (w * s)[:, None], robot_only))
    return Gauges(tuple(named), np.asarray(kept, dtype=int), np.asarray(dropped, dtype=int), rank,
                  tuple(problem.names))
