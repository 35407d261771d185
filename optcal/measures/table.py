"""Reading a block's CSV file: joint columns, value columns, empty cells (missing readings).

A block file has a header row and one observation per data row (rows numbered from 1, the
header is row 0). Joint columns are ``q1..qN`` (or the block's ``joints: [names]``) in the
robot's units; lengths are in the robot's length unit unless the block says ``unit: m|mm``.
An empty cell is a missing reading only when the block says ``missing: allowed``; otherwise it
is an error naming the file, the block, the row and the column, like a non-numeric cell.
"""
from __future__ import annotations

import numpy as np

from ..checks import number_text
from ..data.csv_io import ANGLE_UNITS, LENGTH_UNITS
from ..errors import DataError, where
from ..io_read import read_csv_rows
from ..limits import MAX_MEASUREMENTS

KIND = "measurement file"


class BlockTable:
    """The rows of one block file (see the module docstring).

    Parameters
    ----------
    path : Path
    label : str
        The block as named in messages (``block 3 (pivot)``).
    missing : bool
        Whether empty cells are allowed (read as NaN).
    """

    def __init__(self, path, label: str, missing: bool, mapping=None):
        self.path, self.label, self.missing, self.mapping = path, label, missing, mapping
        rows = read_csv_rows(path, KIND)
        if not rows or not any(c.strip() for c in rows[0]):
            raise DataError(f"{self.where()}: empty file (a header row is required)")
        self.header = [c.strip() for c in rows[0]]
        self.rows = [r for r in rows[1:] if any(c.strip() for c in r)]
        if len(self.rows) > MAX_MEASUREMENTS:
            raise DataError(f"{self.where()}: {len(self.rows)} data rows, at most {MAX_MEASUREMENTS}")

    def where(self, **kw) -> str:
        return f"{where(KIND, self.path, **kw)}, {self.label}"

    def has(self, column: str) -> bool:
        return column in self.header

    def columns(self, names, *, missing: bool | None = None) -> np.ndarray:
        """Values of the columns ``names``, ``(M, len(names))``; NaN for an allowed empty cell.

        Raises
        ------
        DataError
            A column not in the header, a row with the wrong number of fields, an empty cell
            without ``missing: allowed``, a non-finite value.
        """
        allow = self.missing if missing is None else missing
        for c in names:
            if c not in self.header:
                raise DataError(f"{self.where(column=c)}: missing column (the header has "
                                f"{', '.join(self.header[:12])}{' ...' if len(self.header) > 12 else ''})")
        idx = [self.header.index(c) for c in names]
        out = np.empty((len(self.rows), len(names)))
        for r, row in enumerate(self.rows, start=1):
            if len(row) != len(self.header):
                raise DataError(f"{self.where(row=r)}: {len(row)} fields, the header has {len(self.header)}")
            for k, (i, c) in enumerate(zip(idx, names)):
                cell = row[i].strip()
                if not cell:
                    if not allow:
                        raise DataError(f"{self.where(row=r, column=c)}: empty cell (a missing reading "
                                        f"needs 'missing: allowed' on the block)")
                    out[r - 1, k] = np.nan
                    continue
                out[r - 1, k] = number_text(cell, self.where(row=r, column=c), DataError)
        return out

    def joints(self, robot, names=None) -> np.ndarray:
        """Joint values in internal units, ``(M, N)`` (no cell may be empty)."""
        if self.mapping is not None:
            m = self.mapping
            q = self.columns(m.joints, missing=False) if len(m.joints) == robot.n_joints else None
            if q is None:
                raise DataError(f"{self.where()}: the mapping names {len(m.joints)} joint columns, robot "
                                f"'{robot.name}' has {robot.n_joints} joints")
            for i, joint in enumerate(robot.joints):
                q[:, i] *= (ANGLE_UNITS[m.joint_unit] if joint.is_revolute
                            else LENGTH_UNITS[m.length_unit] / robot.meters_per_length_unit)
            return q
        names = list(names) if names is not None else [f"q{i}" for i in range(1, robot.n_joints + 1)]
        if len(names) != robot.n_joints:
            raise DataError(f"{self.where()}: {len(names)} joint columns named, robot '{robot.name}' has "
                            f"{robot.n_joints} joints")
        q = self.columns(names, missing=False)
        for i in range(robot.n_joints):
            q[:, i] /= robot.joint_factor(i)
        return q

    def positions(self, robot, unit=None) -> np.ndarray:
        """The ``x, y, z`` columns (or the mapping's) in the robot's length unit, ``(M, 3)``."""
        if self.mapping is not None:
            m = self.mapping
            return self.columns(m.position) * LENGTH_UNITS[m.length_unit] / robot.meters_per_length_unit
        return self.columns(("x", "y", "z")) * self.length_factor(robot, unit)

    def length_factor(self, robot, unit) -> float:
        """Robot length units per file length unit (``unit`` None: the robot's own)."""
        if unit is None:
            return 1.0
        return LENGTH_UNITS[unit] / robot.meters_per_length_unit
