"""``pose``: a camera or tracker reports the tool frame.

Residual (6 rows): ``p(q) - y_p`` (length unit) and ``vee(skew(R_meas^T R(q)))`` (radians, end
frame), the same model as a pose CSV. The rotation rows are weighted by the rotation scale
(the block's ``sigma / sigma_rotation``, default the robot's characteristic length ``L``).
Columns ``x, y, z`` and ``rx, ry, rz`` (rotation vector, radians) or ``qw, qx, qy, qz``, or a
column mapping's (``mapping: map.yaml``, :mod:`optcal.data.csv_io`). With
``missing: allowed`` an empty coordinate drops its row; an empty orientation cell drops the three
rotation rows (a rotation needs all its cells).
"""
from __future__ import annotations

import numpy as np

from ..errors import DataError
from ..kinematics.symbolic import vee_skew
from ..data.csv_io import _rotations
from .position import PositionType

import casadi as ca


class PoseType(PositionType):
    name = "pose"
    fields = ("joints", "sigma_rotation", "mapping")
    missing_allowed = True
    point_rows = False  # its rotation rows are no point
    has_rotation = True
    sees_orientation = True
    rotation_rows = slice(3, 6)

    def rows(self, spec) -> int:
        return 6

    def y_width(self, spec) -> int:
        return 12

    def residual(self, T, nu, y, spec):
        R_meas = ca.reshape(y[3:12], 3, 3)
        return ca.vertcat(T[:3, 3] - y[0:3], vee_skew(R_meas.T @ T[:3, :3]))

    def targets(self, ms) -> np.ndarray:
        """``[p (3), vec(R) column-major (9)]`` per observation of a measurement set, ``(M, 12)``
        (:meth:`optcal.data.MeasurementSet.pose_targets`)."""
        return ms.pose_targets()

    def row_scale(self, rotation_scale: float) -> np.ndarray:
        return np.array([1.0, 1.0, 1.0, rotation_scale, rotation_scale, rotation_scale])

    def read(self, table, spec, robot):
        from scipy.spatial.transform import Rotation

        Q = table.joints(robot, spec.get("joints"))
        pos = table.positions(robot, spec.get("unit"))
        m = table.mapping
        if m is not None:
            if m.orientation is None:
                raise DataError(f"{table.where()}: the column mapping '{m.source}' names no orientation "
                                f"columns (a pose block needs them)")
            o = table.columns(m.orientation)
            seen = np.all(np.isfinite(o), axis=1)
            R = np.tile(np.eye(3), (len(o), 1, 1))
            if seen.any():
                R[seen] = _rotations(o[seen], m, table.path)
        elif all(table.has(c) for c in ("rx", "ry", "rz")):
            o = table.columns(("rx", "ry", "rz"))
            seen = np.all(np.isfinite(o), axis=1)
            R = np.tile(np.eye(3), (len(o), 1, 1))
            R[seen] = Rotation.from_rotvec(o[seen]).as_matrix()
        elif all(table.has(c) for c in ("qw", "qx", "qy", "qz")):
            o = table.columns(("qw", "qx", "qy", "qz"))
            seen = np.all(np.isfinite(o), axis=1)
            norm = np.linalg.norm(o[seen], axis=1)
            bad = np.flatnonzero(np.abs(norm - 1.0) > 1e-6)
            if bad.size:
                row = int(np.flatnonzero(seen)[bad[0]]) + 1
                raise DataError(f"{table.where(row=row, column='qw')}: quaternion norm {norm[bad[0]]:.9g} is not 1")
            R = np.tile(np.eye(3), (len(o), 1, 1))
            w = o[seen] / norm[:, None]
            R[seen] = Rotation.from_quat(np.hstack([w[:, 1:], w[:, :1]])).as_matrix()
        else:
            raise DataError(f"{table.where(column='rx')}: missing column (a pose block needs rx, ry, rz "
                            f"or qw, qx, qy, qz)")
        Y = np.hstack([np.nan_to_num(pos), R.transpose(0, 2, 1).reshape(-1, 9)])  # R column-major
        mask = np.hstack([np.isfinite(pos), np.repeat(seen[:, None], 3, axis=1)])
        return Q, Y, mask
