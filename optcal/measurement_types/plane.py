"""``plane``: the tool point touches a plane, ``r = n . p(q) - d`` (1 row, length unit).

* unknown plane (``plane: <name>``): the unit normal is kept unit by construction,
  ``n = (n0 + a u + b v) / ||n0 + a u + b v||`` with ``n0`` the start normal and ``u, v`` a fixed
  orthonormal basis of its tangent plane (a local chart of the sphere, Ceres' ``SphereManifold``
  idea): the nuisance unknowns are ``plane_<name>_tilt_u``, ``plane_<name>_tilt_v``
  (dimensionless) and ``plane_<name>_offset`` (``d``, length unit), and the normal's sign and norm
  are no gauge. Start: SVD fit of the nominal tool points (``n0`` the singular vector of the
  smallest singular value, oriented so that ``d >= 0``). A block needs at least 4 rows (three
  points only locate the plane), and the nominal tool points of every row touching the plane
  must span it: rows on one line, or all at one point (the same joint vector every time), leave
  the plane's tilt about that line undetermined and are refused in one line naming the block
  (:func:`span_defect`: the second singular value of the centred points below
  :data:`SPAN_RTOL` times the first, or both below :data:`POINT_RTOL` times the points' distance
  from the base origin).
* known plane (``known: {normal: [nx, ny, nz], offset: d}``, base frame): no unknown; e.g.
  one-coordinate probing against a datum face. The plane is ``n . p = d`` as written: the normal
  need not be unit, and normal and offset are divided together by ``|n|`` (``[0, 0, 2]`` with
  offset 10 is the plane ``z = 5``, as ``[0, 0, 1]`` with offset 5).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import ProblemError, where
from .base import Entity, MeasureType

SPAN_RTOL = 1e-6
"""Rows on one line: the centred tool points' second singular value below this times the first."""
POINT_RTOL = 1e-9
"""Rows at one point: the points' RMS spread below this times their largest distance from the origin."""


def plane_entity(name: str, frame=None) -> Entity:
    return Entity("plane", name, (f"plane_{name}_tilt_u", f"plane_{name}_tilt_v", f"plane_{name}_offset"),
                  (True, True, False), frame)


def tangent_basis(n0):
    """Orthonormal ``u, v`` with ``n0, u, v`` right-handed, ``(3,), (3,)``."""
    n0 = np.asarray(n0, dtype=float)
    a = np.eye(3)[int(np.argmin(np.abs(n0)))]
    u = np.cross(n0, a)
    u /= np.linalg.norm(u)
    return u, np.cross(n0, u)


def fit_plane(points):
    """Least-squares plane of ``points`` ``(K, 3)``: unit normal ``(3,)`` and offset (``d >= 0``)."""
    c = points.mean(axis=0)
    n = np.linalg.svd(points - c, full_matrices=False)[2][-1]
    d = float(n @ c)
    return (-n, -d) if d < 0 else (n, d)


def span_defect(points) -> str | None:
    """Why the tool points ``points`` ``(K, 3)`` do not determine a plane (None when they span one):
    all at one point, or all on one line (see the module docstring for the tolerances)."""
    c = points.mean(axis=0)
    sv = np.linalg.svd(points - c, compute_uv=False) / np.sqrt(len(points))
    scale = max(float(np.max(np.linalg.norm(points, axis=1))), 1e-300)
    if sv[0] <= POINT_RTOL * scale:
        return "all at one point"
    if sv[1] <= SPAN_RTOL * sv[0] or sv[1] <= POINT_RTOL * scale:
        return "on one line"
    return None


def normal_of(value, frame) -> np.ndarray:
    """Unit normal of plane parameters ``value`` ``(3,)`` with ``frame`` = ``[n0, u, v]`` ``(9,)``."""
    n0, u, v = np.asarray(frame, dtype=float).reshape(3, 3)
    n = n0 + value[0] * u + value[1] * v
    return n / np.linalg.norm(n)


class PlaneType(MeasureType):
    name = "plane"
    fields = ("joints", "plane", "known")
    why_rows = " (three points only locate the plane)"

    def check(self, spec, at):
        if ("plane" in spec) == ("known" in spec):
            at.fail("plane", "a plane block names an unknown plane ('plane: <name>') or gives a known one "
                             "('known: {normal, offset}'), exactly one of them")
        if "known" not in spec:
            return spec
        k = at.checks.mapping(spec["known"], at.key("known"), ("normal", "offset"), ("normal", "offset"))
        n = np.array(at.checks.numbers(k["normal"], at.key("known.normal")), dtype=float)
        if n.shape != (3,) or not np.linalg.norm(n) > 0:
            at.fail("known.normal", f"expected three numbers, not all zero, got {n.tolist()}")
        return {**spec, "known": {"normal": n.tolist(), "offset": at.number(k["offset"], "known.offset")}}

    def structure(self, spec) -> tuple:
        return (self.name, "known" in spec)

    def spec_of(self, key) -> dict:
        return {"type": self.name, **({"known": {}} if key[1] else {"plane": "p"})}

    def rows(self, spec) -> int:
        return 1

    def y_width(self, spec) -> int:
        return 4 if "known" in spec else 9

    def min_rows(self, spec) -> int:
        return 1 if "known" in spec else 4

    def entities(self, spec):
        return [] if "known" in spec else [plane_entity(str(spec["plane"]))]

    def residual(self, T, nu, y, spec):
        p = T[:3, 3]
        if "known" in spec:
            return ca.dot(y[0:3], p) - y[3]
        n = y[0:3] + nu[0] * y[3:6] + nu[1] * y[6:9]
        return ca.dot(n, p) / ca.sqrt(ca.dot(n, n)) - nu[2]

    def start_parts(self, entity, parts):
        """``(value (3,), frame (9,))``: tilts 0 and the SVD plane of the nominal tool points.

        Raises
        ------
        ProblemError
            The points do not span a plane (:func:`span_defect`), naming the first block.
        """
        points = np.concatenate([T0[:, :3, 3] for _, T0 in parts])
        why = span_defect(points)
        if why is not None:
            b = parts[0][0]
            blocks = f"the {len(points)} rows of plane '{entity.name}'" + (
                f" ({len(parts)} blocks)" if len(parts) > 1 else "")
            raise ProblemError(f"{b.origin or where('measurement file', b.source)}, field 'file': {blocks} have their "
                               f"tool points {why}: an unknown plane needs points that span it (touch it at 4 or more "
                               f"places not on one line)")
        n0, d = fit_plane(points)
        u, v = tangent_basis(n0)
        return np.array([0.0, 0.0, d]), np.concatenate([n0, u, v])

    def read(self, table, spec, robot):
        Q = table.joints(robot, spec.get("joints"))
        if "known" in spec:
            n = np.asarray(spec["known"]["normal"], dtype=float)
            d = float(spec["known"]["offset"]) * table.length_factor(robot, spec.get("unit")) / np.linalg.norm(n)
            n = n / np.linalg.norm(n)  # n . p = d as written: both divided by |n|
            Y = np.tile(np.concatenate([n, [d]]), (len(Q), 1))
        else:
            Y = np.zeros((len(Q), 9))  # the plane's frame, set once the start is known
        return Q, Y, np.ones((len(Q), 1), dtype=bool)
