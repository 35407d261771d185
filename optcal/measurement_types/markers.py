"""``markers``: a motion-capture system reports several markers on the tool per row.

Residual (3 rows per marker): ``R(q) m_j + t(q) - y_j`` with ``T(q) = [R, t]`` the end frame and
``m_j`` = ``marker_<name>_x|y|z`` the marker's unknown offset in the end frame. Columns
``x_<m>, y_<m>, z_<m>`` per marker; with ``missing: allowed`` any marker (or coordinate) may be
empty in any row: that row keeps the markers it has. Start: the least-squares offsets given the
nominal end frames, ``m_j = mean_i R_i^T (y_ij - t_i)`` over the rows that see marker ``j``.
Three or more markers make the pose observable.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..checks import show
from ..errors import DataError
from .base import MeasureType, marker_entity


class MarkersType(MeasureType):
    name = "markers"
    fields = ("joints", "markers")
    required = ("file", "markers")
    missing_allowed = True
    point_rows = True
    sees_orientation = True  # several points on the tool per row

    def check(self, spec, at):
        ms = spec["markers"]
        if (not isinstance(ms, list) or not ms or not all(isinstance(m, str) and m.isidentifier() for m in ms)
                or len(set(ms)) != len(ms)):
            at.fail("markers", f"expected a list of distinct names, got {show(ms)}")
        return spec

    def structure(self, spec) -> tuple:
        return (self.name, len(spec["markers"]))

    def spec_of(self, key) -> dict:
        return {"type": self.name, "markers": [f"m{j}" for j in range(key[1])]}

    def rows(self, spec) -> int:
        return 3 * len(spec["markers"])

    def y_width(self, spec) -> int:
        return 3 * len(spec["markers"])

    def entities(self, spec):
        return [marker_entity(str(m)) for m in spec["markers"]]

    def residual(self, T, nu, y, spec):
        R, t = T[:3, :3], T[:3, 3]
        return ca.vertcat(*[R @ nu[3 * j:3 * j + 3] + t - y[3 * j:3 * j + 3] for j in range(len(spec["markers"]))])

    def start_parts(self, entity, parts):
        sums, count = np.zeros(3), 0
        for block, T0 in parts:
            j = [str(m) for m in block.spec["markers"]].index(entity.name)
            y = block.Y[:, 3 * j:3 * j + 3]
            seen = np.all(block.weights[:, 3 * j:3 * j + 3] > 0, axis=1)
            local = np.einsum("mji,mj->mi", T0[seen, :3, :3], y[seen] - T0[seen, :3, 3])
            sums += local.sum(axis=0)
            count += int(seen.sum())
        if count == 0:
            raise DataError(f"{parts[0][0].source}, {parts[0][0].label}: marker '{entity.name}' is not seen "
                            f"in any row with all three coordinates")
        return sums / count

    def read(self, table, spec, robot):
        Q = table.joints(robot, spec.get("joints"))
        cols = [f"{c}_{m}" for m in spec["markers"] for c in "xyz"]
        Y = table.columns(cols) * table.length_factor(robot, spec.get("unit"))
        return Q, np.nan_to_num(Y), np.isfinite(Y)
