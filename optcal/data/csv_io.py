"""Measurement CSV files: the docs/spec.md section 3 layout and other tools' layouts by explicit mapping.

docs/spec.md layout (:func:`spec_mapping`): header row; ``q1..qN`` joint values in the robot's units
(revolute in the robot's angle unit, prismatic in its length unit), ``x, y, z`` tool position
in the robot's length unit and, for pose data, either ``rx, ry, rz`` (rotation vector, radians)
or ``qw, qx, qy, qz`` (unit quaternion). Other columns are ignored.

Other layouts: a :class:`ColumnMapping` declares the columns and the units, e.g. for a UR10
camera calibration export (metres, RPY radians, joints by name)::

    joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
    position: [x1, y1, z1]
    orientation: [phix1, phiy1, phiz1]
    orientation_kind: rpy          # rpy (URDF: R = Rz(yaw) Ry(pitch) Rx(roll)) | rotvec | quaternion (w, x, y, z)
    orientation_unit: rad          # rpy / rotvec angles: rad | deg
    length_unit: m                 # of the position columns (and prismatic joints): m | mm
    joint_unit: rad                # of the revolute joint columns: rad | deg

(top-level keys, or under a ``mapping:`` key, of a YAML file: :func:`load_mapping`). Nothing is
guessed: ``joints``, ``position``, ``length_unit`` and ``joint_unit`` are required, and
``orientation`` needs ``orientation_kind``.

Validation (:class:`~optcal.errors.DataError`, one line with the file, row and column; data rows
are numbered from 1, the header is row 0): a missing column of the mapping, a row with the wrong
number of fields, an empty or non-finite value, a joint value outside the robot's limits, a
quaternion whose norm is not 1 (within 1e-6). No row is skipped or dropped.
"""
from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np

from ..checks import Checks, magnitudes, number_text
from ..errors import DataError, OptcalError, where
from ..io_atomic import write_text_atomic
from ..io_yaml import safe_load_yaml
from ..io_read import read_csv_rows
from ..limits import MAX_MEASUREMENTS
from ..transforms import quaternion_to_matrix, rotvec_to_matrix, rpy_to_matrix
from .csv_fast import read_numeric_table
from .header_hint import ROBOT_SUFFIXES, header_hint
from .measurements import MeasurementSet

KIND = "measurement file"
MAPPING_KIND = "column mapping"
ORIENTATION_KINDS = {"rpy": 3, "rotvec": 3, "quaternion": 4}
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
MAPPING_KEYS = ("joints", "position", "orientation", "orientation_kind", "orientation_unit",
                "length_unit", "joint_unit")
QUATERNION_TOL = 1e-6
MAX_COLUMNS = 1000
"""Most columns a mapping names for one quantity (joints)."""


@dataclass(frozen=True)
class ColumnMapping:
    """Which CSV columns hold what, in which units (see the module docstring).

    Attributes
    ----------
    joints : tuple of str
        One column per joint, base to tip.
    position : tuple of str
        The ``x, y, z`` columns.
    orientation : tuple of str or None
        3 columns (rpy / rotvec) or 4 (quaternion ``w, x, y, z``).
    orientation_kind : {'rpy', 'rotvec', 'quaternion'} or None
    orientation_unit : {'rad', 'deg'}
        Unit of rpy / rotvec angles.
    length_unit : {'m', 'mm'}
        Unit of the position columns and of prismatic joint columns.
    joint_unit : {'rad', 'deg'}
        Unit of revolute joint columns.
    source : str
        Where the mapping came from (for messages).
    """

    joints: tuple
    position: tuple
    length_unit: str
    joint_unit: str
    orientation: tuple | None = None
    orientation_kind: str | None = None
    orientation_unit: str = "rad"
    source: str = "<mapping>"

    @classmethod
    def from_dict(cls, data, source: str = "<mapping>") -> "ColumnMapping":
        """Build and validate a mapping from a dict (a YAML block).

        Raises
        ------
        DataError
            Unknown or missing keys, wrong types, unknown units or orientation kinds.
        """
        c = Checks(MAPPING_KIND, source, DataError)
        if not isinstance(data, dict):  # the type only: a file that is not a mapping is not echoed
            c.fail(None, f"expected a mapping of {', '.join(MAPPING_KEYS)}, got {type(data).__name__}")
        c.mapping(data, None, MAPPING_KEYS)
        for key in ("joints", "position", "length_unit", "joint_unit"):
            if key not in data:
                c.fail(key, "required (units are declared, never guessed)")

        def names(key, count=None):
            if count is not None:
                cols = c.items(data[key], key, length=count, what="column names")
            else:
                cols = c.items(data[key], key, maximum=MAX_COLUMNS, what="column names")
            return tuple(c.string(col, f"{key}[{k}]") for k, col in enumerate(cols, start=1))

        orientation = kind = None
        if data.get("orientation") is not None:
            if "orientation_kind" not in data:
                c.fail("orientation_kind", "required with 'orientation' (rpy, rotvec or quaternion)")
            kind = c.choice(data["orientation_kind"], "orientation_kind", tuple(ORIENTATION_KINDS))
            orientation = names("orientation", ORIENTATION_KINDS[kind])
        elif "orientation_kind" in data:
            c.fail("orientation", "required with 'orientation_kind'")
        joints, position = names("joints"), names("position", 3)
        _check_distinct(source, (("joints", joints), ("position", position), ("orientation", orientation or ())))
        return cls(joints=joints, position=position,
                   length_unit=c.choice(data["length_unit"], "length_unit", tuple(LENGTH_UNITS)),
                   joint_unit=c.choice(data["joint_unit"], "joint_unit", tuple(ANGLE_UNITS)), orientation=orientation,
                   orientation_kind=kind,
                   orientation_unit=c.choice(data.get("orientation_unit", "rad"), "orientation_unit", tuple(ANGLE_UNITS)),
                   source=str(source))

    def columns(self) -> tuple:
        """Every column the mapping reads."""
        return self.joints + self.position + (self.orientation or ())


def _check_distinct(source, groups) -> None:
    """DataError naming the mapping field when a column is named twice (one column, one quantity)."""
    first = {}
    for key, cols in groups:
        for c in cols:
            if c in first:
                other = "" if first[c] == key else f" (also in '{first[c]}')"
                raise DataError(f"{where(MAPPING_KIND, source, field=key)}: column '{c}' is named twice"
                                f"{other}; each column holds one quantity")
            first[c] = key


def load_mapping(path) -> ColumnMapping:
    """Read a :class:`ColumnMapping` from a YAML file (keys at top level or under ``mapping:``)."""
    try:
        data = safe_load_yaml(path, "column mapping file")
    except OptcalError as exc:
        raise DataError(str(exc)) from None
    if isinstance(data, dict) and set(data) == {"mapping"}:
        data = data["mapping"]
    return ColumnMapping.from_dict(data, source=str(path))


def spec_mapping(robot, header, source: str = "<csv>") -> ColumnMapping:
    """The docs/spec.md section 3 mapping for ``robot`` given a file's header.

    Raises
    ------
    DataError
        A required column is missing, or an orientation set is incomplete or ambiguous.
    """
    n = robot.n_joints
    cols = set(header)
    required = [f"q{i}" for i in range(1, n + 1)] + ["x", "y", "z"]
    for c in required:
        if c not in cols:
            raise DataError(f"{where(KIND, source, column=c)}: missing column (docs/spec.md section 3 needs "
                            f"{', '.join(required)}; {header_hint(header, required)})")
    sets = {"rotvec": ("rx", "ry", "rz"), "quaternion": ("qw", "qx", "qy", "qz")}
    present = {k: [c for c in v if c in cols] for k, v in sets.items()}
    full = [k for k, v in sets.items() if len(present[k]) == len(v)]
    for k, v in sets.items():
        if present[k] and len(present[k]) < len(v):
            missing = next(c for c in v if c not in cols)
            raise DataError(f"{where(KIND, source, column=missing)}: missing column (the orientation "
                            f"columns {', '.join(v)} come together)")
    if len(full) == 2:
        raise DataError(f"{where(KIND, source)}: both rx,ry,rz and qw,qx,qy,qz columns; keep one orientation")
    return ColumnMapping(joints=tuple(required[:n]), position=("x", "y", "z"),
                         length_unit=robot.length_unit, joint_unit=robot.angle_unit,
                         orientation=sets[full[0]] if full else None,
                         orientation_kind=full[0] if full else None, orientation_unit="rad",
                         source="docs/spec.md section 3")


def read_measurement_rows(path) -> tuple[list, list]:
    """Header (stripped names) and data rows (lists of strings) of a measurement CSV, read once.

    For files with text columns beside the measurement (a trials file's pose ids): the rows go to
    :func:`measurements_from_rows` and the caller reads its own columns from the same rows.

    Raises
    ------
    DataError
        A robot file given as the CSV, an unreadable or empty file, a duplicate column, no data rows,
        too many rows.
    """
    _check_not_robot_file(path)
    rows = read_csv_rows(path, KIND)
    if not rows or not any(c.strip() for c in rows[0]):
        raise DataError(f"{where(KIND, path)}: empty file (a header row is required)")
    header = [c.strip() for c in rows[0]]
    dup = next((c for c in header if header.count(c) > 1 and c), None)
    if dup is not None:
        raise DataError(f"{where(KIND, path, column=dup)}: duplicate column in the header")
    if len(rows) == 1:
        raise DataError(f"{where(KIND, path)}: no data rows")
    _check_row_count(len(rows) - 1, path)
    return header, rows[1:]


def _check_not_robot_file(path) -> None:
    if str(path).lower().endswith(ROBOT_SUFFIXES):
        raise DataError(f"{where(KIND, path)}: looks like a robot file, not a measurement CSV; are the "
                        f"arguments swapped? (the robot file comes first, then the CSV)")


def _check_row_count(n_rows: int, path) -> None:
    """DataError naming the file when it has more than :data:`~optcal.limits.MAX_MEASUREMENTS` data rows."""
    if n_rows > MAX_MEASUREMENTS:
        raise DataError(f"{where(KIND, path)}: {n_rows} data rows, at most {MAX_MEASUREMENTS}")


def _parse(rows, header, path, names):
    """Values of the columns ``names`` for every row, ``(M, len(names))`` (validated)."""
    idx = [header.index(c) for c in names]
    out = np.empty((len(rows), len(names)))
    for r, row in enumerate(rows, start=1):
        if len(row) != len(header):
            raise DataError(f"{where(KIND, path, row=r)}: {len(row)} fields, the header has {len(header)}")
        for k, (i, c) in enumerate(zip(idx, names)):
            out[r - 1, k] = number_text(row[i], where(KIND, path, row=r, column=c), DataError, max_abs=math.inf)
    return out


def read_measurements_csv(path, robot, mapping: ColumnMapping | None = None) -> MeasurementSet:
    """Read a measurement CSV into a :class:`MeasurementSet` (internal units).

    Parameters
    ----------
    path : str or Path
    robot : Robot
        Gives the joint count, units and limits.
    mapping : ColumnMapping, optional
        Default: the docs/spec.md layout (:func:`spec_mapping`).

    Raises
    ------
    DataError
        See the module docstring.
    """
    _check_not_robot_file(path)
    table = read_numeric_table(path, KIND)  # vectorized common case; None: validate row by row
    if table is None:
        return measurements_from_rows(path, robot, *read_measurement_rows(path), mapping)
    _check_row_count(len(table[1]), path)
    return measurements_from_rows(path, robot, *table, mapping)


def measurements_from_rows(path, robot, header, rows, mapping: ColumnMapping | None = None) -> MeasurementSet:
    """:func:`read_measurements_csv` of a table already read (:func:`read_measurement_rows`).

    Parameters
    ----------
    path : str or Path
        The file, for messages.
    robot : Robot
    header : list of str
    rows : list of list of str, or ndarray of shape ``(M, len(header))``
        Data rows: text (each parsed and checked cell by cell) or numeric (checked as a whole).
    mapping : ColumnMapping, optional
    """
    if mapping is None:
        mapping = spec_mapping(robot, header, str(path))
    if len(mapping.joints) != robot.n_joints:
        raise DataError(f"{where(MAPPING_KIND, mapping.source, field='joints')}: {len(mapping.joints)} "
                        f"columns, robot '{robot.name}' has {robot.n_joints} joints")
    for c in mapping.columns():
        if c not in header:
            raise DataError(f"{where(KIND, path, column=c)}: missing column named by the "
                            f"{MAPPING_KIND} '{mapping.source}' (the header has {len(header)} columns)")
    names = list(mapping.columns())
    numeric = isinstance(rows, np.ndarray)
    vals = rows[:, [header.index(c) for c in names]] if numeric else _parse(rows, header, path, names)
    magnitudes(vals, lambda r, k: where(KIND, path, row=r + 1, column=names[k]), DataError)
    n = robot.n_joints
    length = LENGTH_UNITS[mapping.length_unit] / robot.meters_per_length_unit  # robot units per file unit
    q = vals[:, :n].copy()
    for i, joint in enumerate(robot.joints):
        q[:, i] *= ANGLE_UNITS[mapping.joint_unit] if joint.is_revolute else length
    _check_limits(q, robot, path, mapping)
    positions = vals[:, n:n + 3] * length
    rotations = None
    if mapping.orientation is not None:
        rotations = _rotations(vals[:, n + 3:], mapping, path)
    return MeasurementSet(q, positions, rotations, source=str(path))


def _check_limits(q, robot, path, mapping):
    lim = robot.joint_limits()
    span = lim[:, 1] - lim[:, 0]
    slack = 1e-9 * np.maximum(span, 1.0)
    bad = (q < lim[:, 0] - slack) | (q > lim[:, 1] + slack)
    if np.any(bad):
        r, i = map(int, np.argwhere(bad)[0])
        f = robot.joint_factor(i)
        unit = robot.angle_unit if robot.joints[i].is_revolute else robot.length_unit
        raise DataError(f"{where(KIND, path, row=r + 1, column=mapping.joints[i])}: joint {i + 1} value "
                        f"{q[r, i] * f:.6g} {unit} is outside the limits [{lim[i, 0] * f:g}, {lim[i, 1] * f:g}] {unit}")


def _rotations(v, mapping, path):
    kind = mapping.orientation_kind
    if kind == "quaternion":
        norm = np.linalg.norm(v, axis=1)
        bad = np.flatnonzero(np.abs(norm - 1.0) > QUATERNION_TOL)
        if bad.size:
            r = int(bad[0])
            raise DataError(f"{where(KIND, path, row=r + 1, column=mapping.orientation[0])}: quaternion "
                            f"norm {norm[r]:.9g} is not 1 (tolerance {QUATERNION_TOL:g})")
        return quaternion_to_matrix(v)
    angles = v * ANGLE_UNITS[mapping.orientation_unit]
    _check_angle_sizes(angles, kind, mapping, path)
    if kind == "rpy":
        return rpy_to_matrix(angles)
    return rotvec_to_matrix(angles)


def _check_angle_sizes(angles, kind: str, mapping, path) -> None:
    """DataError (row, column) for orientation angles no instrument writes in radians: a rotation
    vector longer than pi (every rotation has one of norm <= pi) or an RPY angle beyond 2 pi. Those
    are degrees read as radians (or a wrong column); the message says how to declare degrees."""
    with np.errstate(over="ignore", invalid="ignore"):
        size = (np.linalg.norm(angles, axis=1) if kind == "rotvec" else np.max(np.abs(angles), axis=1))
    limit = math.pi if kind == "rotvec" else 2.0 * math.pi
    bad = np.flatnonzero(~(size <= limit * (1.0 + 1e-9)))
    if not bad.size:
        return
    r = int(bad[0])
    c = int(np.argmax(np.abs(angles[r]))) if np.all(np.isfinite(angles[r])) else 0
    what = (f"rotation vector norm {size[r]:.6g} rad exceeds pi" if kind == "rotvec"
            else f"angle {angles[r, c]:.6g} rad exceeds 2 pi")
    unit = "" if mapping.orientation_unit == "rad" else " (after the mapping's degree conversion)"
    raise DataError(f"{where(KIND, path, row=r + 1, column=mapping.orientation[c])}: {what}{unit}: values that "
                    f"look like degrees; orientations are radians here (declare orientation_unit: deg in a "
                    f"--mapping for degrees)")


def write_measurements_csv(path, robot, ms: MeasurementSet) -> None:
    """Write ``ms`` as a docs/spec.md section 3 CSV (robot units; rotations as ``rx, ry, rz``), atomically.

    Weights and covariances are not part of the docs/spec.md layout and are not written.
    """
    from scipy.spatial.transform import Rotation

    n = robot.n_joints
    if ms.q.shape[1] != n:
        raise DataError(f"{where(KIND, path)}: {ms.q.shape[1]} joint values per row, robot "
                        f"'{robot.name}' has {n} joints")
    header = [f"q{i}" for i in range(1, n + 1)] + ["x", "y", "z"]
    q = np.asarray(ms.q) * np.array([robot.joint_factor(i) for i in range(n)])
    cols = [q, np.asarray(ms.positions)]
    if ms.rotations is not None:
        header += ["rx", "ry", "rz"]
        cols.append(Rotation.from_matrix(np.asarray(ms.rotations)).as_rotvec())
    data = np.hstack(cols)
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    for row in data:
        buf.write(",".join(repr(float(v)) for v in row) + "\n")
    write_text_atomic(path, buf.getvalue())
