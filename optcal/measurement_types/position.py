"""``position``: a tracker reports the tool point, ``r = p(q) - y`` (3 rows, robot length unit).

Columns ``q1..qN``, ``x, y, z`` (or a column mapping's, ``mapping: map.yaml``); an empty coordinate (with ``missing: allowed``) drops that one
row of the observation (weight 0), the other coordinates stay.
"""
from __future__ import annotations

import numpy as np

from ..errors import ProblemError, where
from .base import Block, MeasureType

POSITION_COLUMNS = ("x", "y", "z")


class PositionType(MeasureType):
    name = "position"
    fields = ("joints", "mapping")
    missing_allowed = True
    point_rows = True
    tool_reading = True
    rotation_rows = slice(3, 3)  # none

    def rows(self, spec) -> int:
        return 3

    def y_width(self, spec) -> int:
        return 3

    def residual(self, T, nu, y, spec):
        return T[:3, 3] - y[0:3]

    def read(self, table, spec, robot):
        Q = table.joints(robot, spec.get("joints"))
        Y = table.positions(robot, spec.get("unit"))
        return Q, Y, np.isfinite(Y)

    # ---- a measurement set (a CSV) as one block ----------------------------------------------
    def targets(self, ms) -> np.ndarray:
        """Observation data ``(M, y_width)`` of a :class:`~optcal.data.MeasurementSet`."""
        return np.asarray(ms.positions)

    def row_scale(self, rotation_scale: float) -> np.ndarray:
        """Whitening of one observation's rows without covariances, ``(rows,)``: 1 per length row
        (a pose's rotation rows: ``rotation_scale``, a rotation error counted as a lever's length)."""
        return np.ones(3)


def block_from_measurements(mt, index: int, path, ms, session, noise, robot, joint_side=None) -> Block:
    """Block ``index`` of type ``mt`` (position or pose) holding the measurement set ``ms``: the
    weights are ``1/sigma`` (``noise.position``, else 1) times the type's :meth:`row_scale`
    (rotation rows: ``1/sigma_rotation``, else ``L/sigma``) times the root of the per-row
    weights; ``session`` None: the first session; ``joint_side`` (``motor`` | ``link``) the
    block's ``joint_side`` field when given."""
    if mt.has_rotation and ms.rotations is None:
        raise ProblemError(f"{where('measurement file', path)}: --measure {mt.name}, but the file has no orientation "
                           f"columns (rx, ry, rz or qw, qx, qy, qz, or a mapping's orientation)")
    sigma = 1.0 if noise.position is None else noise.position
    sr = getattr(noise, "rotation", None)
    w = np.tile(mt.row_scale(robot.characteristic_length()) / sigma, (ms.n_poses, 1))
    if sr is not None:
        w[:, 3:] = 1.0 / sr
    if ms.weights is not None:
        w *= np.sqrt(np.asarray(ms.weights, dtype=float))[:, None]
    spec = {"type": mt.name, "file": str(path), **({} if session is None else {"session": session}),
            **({} if joint_side is None else {"joint_side": joint_side})}
    return Block(mt, index, spec, str(path), np.asarray(ms.q, dtype=float), mt.targets(ms), w, [], sigma)
