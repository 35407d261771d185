"""Trials files of ``optcal accuracy``: repeated measurements of commanded poses (ISO 9283).

A trials file is a measurement CSV (docs/spec.md section 3, or a column mapping's layout; read once,
by :func:`optcal.data.csv_io.measurements_from_rows`, so its cells, units and joint limits are
checked the same way) with two more columns: ``cycle`` (an integer: the test cycle) and ``pose`` (the
commanded pose's id, any text). Every cycle measures every pose once; a pose id is one command
(the same joints in every cycle). Pose ids keep the order in which they first appear.

Bad input is a :class:`~optcal.errors.DataError` of one line naming the file and the row: an empty
or non-integer cycle, an empty pose id, a pose measured once (no repeatability), a pose measured
twice in one cycle, a cycle lacking a pose (cycles of different lengths), a pose id commanded
with other joints than in its first row.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import integer_text, show
from ..data.csv_io import measurements_from_rows, read_measurement_rows, spec_mapping
from ..errors import DataError, where

KIND = "trials file"
COLUMNS = ("cycle", "pose")
JOINT_RTOL = 1e-9
"""Two commands of one pose id agree when their joints differ by at most this, relative (to 1 or
the joint value, whichever is larger; internal units)."""


@dataclass(frozen=True, eq=False)
class Trials:
    """Attained poses of ``C`` cycles of ``P`` commanded poses (internal units).

    Attributes
    ----------
    poses : tuple of str
        Pose ids, ``(P,)``, in order of first appearance.
    cycles : tuple of int
        Cycle numbers, ``(C,)``, in order of first appearance.
    q : ndarray, shape ``(P, N)``
        Commanded joints of each pose.
    positions : ndarray, shape ``(C, P, 3)``
        Attained (measured) positions, measurement frame, robot length unit.
    rotations : ndarray, shape ``(C, P, 3, 3)``, or None
        Attained orientations when the file has orientation columns.
    rows : ndarray of int, shape ``(C, P)``
        Data row (1-based) of each measurement, for messages.
    source : str
        The file.
    """

    poses: tuple
    cycles: tuple
    q: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray | None
    rows: np.ndarray
    source: str

    @property
    def n_cycles(self) -> int:
        """Number of cycles ``C``."""
        return len(self.cycles)


def _ids(path, header, rows):
    """``(cycle, pose)`` of every data row (validated)."""
    for c in COLUMNS:
        if c not in header:
            raise DataError(f"{where(KIND, path, column=c)}: missing column (a trials file has 'cycle' "
                            f"and 'pose' besides the measurement columns)")
    ic, ip = header.index("cycle"), header.index("pose")
    cycles, poses = [], []
    for r, row in enumerate(rows, start=1):
        cycles.append(integer_text(row[ic], where(KIND, path, row=r, column="cycle"), DataError))
        pose = row[ip].strip()
        if not pose:
            raise DataError(f"{where(KIND, path, row=r, column='pose')}: empty pose id")
        poses.append(pose)
    return cycles, poses


def _first_order(values) -> list:
    return list(dict.fromkeys(values))


def _check_counts(path, cycles, poses, pose_ids, cycle_ids) -> dict:
    """``{(cycle, pose): row index}``, or DataError for a pose measured once or twice in a cycle, or
    a cycle lacking a pose."""
    seen = {}
    for r, key in enumerate(zip(cycles, poses)):
        if key in seen:
            raise DataError(f"{where(KIND, path, row=r + 1, column='pose')}: pose {show(key[1])} is measured "
                            f"twice in cycle {key[0]} (rows {seen[key] + 1} and {r + 1}); each cycle "
                            f"measures each pose once")
        seen[key] = r
    for pose in pose_ids:
        rows = [r for r, p in enumerate(poses) if p == pose]
        if len(rows) == 1:
            raise DataError(f"{where(KIND, path, row=rows[0] + 1, column='pose')}: pose {show(pose)} is "
                            f"measured once; pose repeatability needs at least 2 cycles of every pose")
    for cycle in cycle_ids:
        missing = [p for p in pose_ids if (cycle, p) not in seen]
        if missing:
            first = cycles.index(cycle)
            count = len(pose_ids) - len(missing)
            raise DataError(f"{where(KIND, path, row=first + 1, column='cycle')}: cycle {cycle} has "
                            f"{count} of the {len(pose_ids)} poses, pose {show(missing[0])} is missing "
                            f"(every cycle measures every pose once)")
    return seen


def _check_commands(path, robot, mapping, q, poses, pose_ids):
    """Commanded joints per pose id ``(P, N)``; DataError naming the row where a pose id is
    commanded with other joints than in its first row."""
    first = {p: poses.index(p) for p in pose_ids}
    ref = q[[first[p] for p in poses]]
    bad = np.abs(q - ref) > JOINT_RTOL * np.maximum(1.0, np.abs(ref))
    if np.any(bad):
        r, i = map(int, np.argwhere(bad)[0])
        f = robot.joint_factor(i)
        unit = robot.angle_unit if robot.joints[i].is_revolute else robot.length_unit
        raise DataError(f"{where(KIND, path, row=r + 1, column=mapping.joints[i])}: pose {show(poses[r])} is "
                        f"commanded with joint {i + 1} = {q[r, i] * f:.9g} {unit} here and "
                        f"{ref[r, i] * f:.9g} {unit} in row {first[poses[r]] + 1}; one pose id is one command")
    return q[[first[p] for p in pose_ids]]


def read_trials_csv(path, robot, mapping=None) -> Trials:
    """Read a trials file (module docstring) into :class:`Trials`.

    Parameters
    ----------
    path : str or Path
    robot : Robot
        Gives the joint count, units and limits.
    mapping : ColumnMapping, optional
        Other layouts of the joint, position and orientation columns (default: docs/spec.md section 3).

    Raises
    ------
    DataError
        One line naming the file and the row (module docstring; the measurement columns as in
        :func:`~optcal.data.csv_io.read_measurements_csv`).
    """
    header, rows = read_measurement_rows(path)  # the file is read once, for both column sets
    ms = measurements_from_rows(path, robot, header, rows, mapping)
    cycles, poses = _ids(path, header, rows)
    mapping = mapping if mapping is not None else spec_mapping(robot, header, str(path))
    pose_ids, cycle_ids = _first_order(poses), _first_order(cycles)
    seen = _check_counts(path, cycles, poses, pose_ids, cycle_ids)
    q = _check_commands(path, robot, mapping, np.asarray(ms.q), poses, pose_ids)
    index = np.array([[seen[(c, p)] for p in pose_ids] for c in cycle_ids], dtype=int)
    positions = np.asarray(ms.positions)[index]
    rotations = None if ms.rotations is None else np.asarray(ms.rotations)[index]
    return Trials(poses=tuple(pose_ids), cycles=tuple(cycle_ids), q=q, positions=positions,
                  rotations=rotations, rows=index + 1, source=str(path))
