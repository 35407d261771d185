"""Display units: lengths in mm or um, angles in deg or mdeg, numbers without e-notation.

URDF and Universal Robots files are in metres and radians, so a calibration's numbers are
``0.000399152 m`` or ``2.4e-05 rad``. Every table, figure axis and console line shows them in
the unit a reader expects instead; files and JSON keep the robot's own units (this is a display
choice only).

* :func:`length_unit` / :func:`angle_unit`: the display unit of a *column* of values, chosen
  from their magnitudes (:data:`LENGTH_UNITS`, :data:`ANGLE_UNITS`), as a :class:`DisplayUnit`
  (name and factor from the robot unit);
* :func:`unit_for`: the same for one robot unit name (``m``, ``mm``, ``rad``, ``deg``);
* :func:`plain`: a number with a fixed count of significant digits, never in e-notation.

A robot file in ``mm`` / ``deg`` keeps its units when its values are in range; only values a
reader would squint at (a column of micrometres written in metres) change unit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..problem.noise import median

METRES = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
"""Length unit name -> metres."""

RADIANS = {"rad": 1.0, "deg": math.pi / 180.0, "mdeg": math.pi / 180.0e3}
"""Angle unit name -> radians."""

LENGTH_UNITS = (("mm", 1.0e-3, 0.1e-3), ("um", 1.0e-6, 0.0))
"""Display length units, ``(name, metres, smallest typical magnitude in metres)``: mm while the
typical magnitude is at least 0.1 mm, um below."""

ANGLE_UNITS = (("deg", math.pi / 180.0, 0.1 * math.pi / 180.0), ("mdeg", math.pi / 180.0e3, 0.0))
"""Display angle units, ``(name, radians, smallest typical magnitude in radians)``: deg while
the typical magnitude is at least 0.1 deg, mdeg below."""

WHOLE_MM = (("mm", 1.0e-3, 1.0e-3), ("um", 1.0e-6, 0.0))
"""Display length units of tables with fixed decimals (accuracy, calibration reports): mm while
the magnitude that sets the unit is at least 1 mm, um below."""

WHOLE_DEG = (("deg", math.pi / 180.0, math.pi / 180.0), ("mdeg", math.pi / 180.0e3, 0.0))
"""Display angle units of the accuracy tables: deg while the magnitude is at least 1 deg, mdeg below."""

SIGNIFICANT = 4
"""Significant digits of :func:`plain` by default."""

ROUNDOFF = 1e-6
"""Display values below this many display units (1e-6 um = 1e-12 m) are round-off: ``~0``."""


@dataclass(frozen=True)
class DisplayUnit:
    """A unit to show values in: ``name`` and ``factor`` from the robot's unit (display value =
    robot value x factor)."""

    name: str
    factor: float

    def __call__(self, value):
        """``value`` (robot unit; scalar or array) in this unit."""
        return np.asarray(value, dtype=float) * self.factor if np.ndim(value) else float(value) * self.factor

    def text(self, value, digits: int = SIGNIFICANT, sign: bool = False) -> str:
        """``value`` (robot unit) shown in this unit by :func:`plain` (no unit name); below
        :data:`ROUNDOFF` of this unit (a noise-free fit's 3e-16 mm) it is ``~0``."""
        if value is not None and 0.0 < abs(float(value) * self.factor) < ROUNDOFF:
            return "~0"
        return plain(None if value is None else float(value) * self.factor, digits, sign)

    def with_name(self, value, digits: int = SIGNIFICANT, sign: bool = False) -> str:
        """``"<value> <name>"``, e.g. ``"0.3992 mm"``."""
        return f"{self.text(value, digits, sign)} {self.name}"


def _typical(values, by: str = "median") -> float:
    """Typical magnitude of a column: the median (``by='median'``: errors, where one outlier
    should not set the unit) or the largest (``by='max'``: nominal geometry, where the long links
    set it) of its finite non-zero absolute values; 0 when there are none."""
    v = np.abs(np.asarray([x for x in np.ravel(np.asarray(values, dtype=object))
                           if x is not None], dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    if not v.size:
        return 0.0
    return float(np.max(v)) if by == "max" else median(v)


def _choose(values, to_si: float, table, by: str = "median") -> DisplayUnit:
    typical = _typical(values, by) * to_si
    if typical == 0.0:          # nothing but zeros: the first (larger) unit
        name, si, _ = table[0]
        return DisplayUnit(name, to_si / si)
    for name, si, smallest in table:
        if typical >= smallest:
            return DisplayUnit(name, to_si / si)
    name, si, _ = table[-1]
    return DisplayUnit(name, to_si / si)


def length_unit(values, robot_unit: str = "m", by: str = "median", table=LENGTH_UNITS) -> DisplayUnit:
    """Display unit (mm or um) of a column of lengths given in ``robot_unit``.

    Parameters
    ----------
    values : array_like, shape (k,)
        The column (robot unit; None / non-finite / zero entries are ignored).
    robot_unit : {'m', 'mm', 'um'}
    by : {'median', 'max'}
        Typical magnitude of the column (:func:`_typical`).
    table : tuple, optional
        The units and where each starts (:data:`LENGTH_UNITS`, or :data:`WHOLE_MM`).
    """
    return _choose(values, METRES[robot_unit], table, by)


def angle_unit(values, robot_unit: str = "rad", by: str = "median", table=ANGLE_UNITS) -> DisplayUnit:
    """Display unit (deg or mdeg) of a column of angles given in ``robot_unit`` (``rad`` / ``deg``);
    ``table``: :data:`ANGLE_UNITS` or :data:`WHOLE_DEG`."""
    return _choose(values, RADIANS[robot_unit], table, by)


def unit_for(kind_or_unit: str, values, length: str = "m", angle: str = "rad", by: str = "median") -> DisplayUnit:
    """Display unit of ``values`` whose robot unit is ``kind_or_unit``: a length unit name
    (``m``, ``mm``), an angle unit name (``rad``, ``deg``), or ``length`` / ``angle`` (then
    ``length`` / ``angle`` give the robot's units). Anything else (``1``, ``-``, a joint-space
    unit the tables do not know) is shown as it is (factor 1)."""
    if kind_or_unit == "length":
        kind_or_unit = length
    elif kind_or_unit == "angle":
        kind_or_unit = angle
    if kind_or_unit in METRES:
        return length_unit(values, kind_or_unit, by)
    if kind_or_unit in RADIANS:
        return angle_unit(values, kind_or_unit, by)
    return DisplayUnit(kind_or_unit, 1.0)


def geometry_unit(kind_or_unit: str, values, length: str = "m", angle: str = "rad") -> DisplayUnit:
    """:func:`unit_for` of a column of nominal geometry (link lengths, twists): set by its
    largest value, so ``[612.7 mm, 0.046 mm]`` stays in mm."""
    return unit_for(kind_or_unit, values, length, angle, by="max")


def at_least(value, robot_unit: str, floor: float = 1e-3, digits: int = 3) -> str:
    """A difference that is round-off when tiny: ``below 0.001 um`` under ``floor`` display
    units, else :func:`shown` (``1.2e-15 m`` is never written out as ``0.0000000012 um``)."""
    unit = unit_for(robot_unit, [value])
    if value is not None and math.isfinite(float(value)) and abs(unit(value)) < floor:
        return f"below {floor:g} {unit.name}"
    return unit.with_name(value, digits)


def plain(value, digits: int = SIGNIFICANT, sign: bool = False) -> str:
    """``value`` with ``digits`` significant digits in positional notation (never ``1e-05``).

    ``-`` for None / NaN, ``inf`` / ``-inf`` as such, ``0`` for zero. Magnitudes of 10^digits and
    above are shown as integers (no digits lost to a mantissa). ``sign``: a ``+`` on positives.
    """
    if value is None:
        return "-"
    v = float(value)
    if math.isnan(v):
        return "-"
    if math.isinf(v):
        return ("+" if sign and v > 0 else "") + ("inf" if v > 0 else "-inf")
    if v == 0.0:
        return "0"
    exponent = math.floor(math.log10(abs(v)))
    decimals = max(0, digits - 1 - exponent)
    text = f"{v:{'+' if sign else ''}.{decimals}f}"
    if float(text) == 0.0:      # rounded away entirely (far below the digits): keep one digit
        text = f"{v:{'+' if sign else ''}.{-exponent}f}"
    return text


def units_by_kind(values, row_units, length: str = "m", angle: str = "rad") -> dict:
    """``{robot unit: DisplayUnit}`` for a table whose rows mix lengths and angles: the length
    rows share one display unit chosen from their values, the angle rows another.

    Parameters
    ----------
    values : sequence of float, shape (k,)
        One value per row (robot units).
    row_units : sequence of str, shape (k,)
        The robot unit of each row (``m``, ``mm``, ``rad``, ``deg``, or anything else, shown as is).
    """
    groups = {}
    for v, u in zip(values, row_units):
        groups.setdefault(u, []).append(v)
    return {u: unit_for(u, vs, length, angle) for u, vs in groups.items()}


def decimals_for(values, unit: DisplayUnit, digits: int = 6) -> int:
    """Decimals that give the largest magnitude of ``values`` (robot unit) ``digits`` significant
    digits in ``unit``: a column of nominal geometry shown to a common resolution, where the
    round-off of a zero (``2.4e-11 m``) reads ``0.000``."""
    v = np.abs(unit(np.asarray([x for x in values if x is not None], dtype=float)))
    v = v[np.isfinite(v) & (v > 0)]
    return 0 if not v.size else max(0, digits - 1 - math.floor(math.log10(float(v.max()))))


def fixed(value, decimals: int) -> str:
    """``value`` with ``decimals`` decimals, positional; a rounded-away value is ``0``, not ``-0.000``."""
    if value is None or not math.isfinite(float(value)):
        return plain(value)
    text = f"{float(value):.{decimals}f}"
    return "0" if float(text) == 0.0 else text


def shown(value, robot_unit: str, digits: int = SIGNIFICANT, sign: bool = False) -> str:
    """One value with its display unit, e.g. ``shown(0.000399152, 'm') == '0.3992 mm'``."""
    return unit_for(robot_unit, [value]).with_name(value, digits, sign)


def stats_text(values: dict, robot_unit: str, digits: int = SIGNIFICANT) -> tuple:
    """``(unit name, "rms 0.3992, mean 0.3, max 0.5")``: named values of one quantity (robot
    unit ``robot_unit``) in one display unit (:func:`unit_for`)."""
    unit = unit_for(robot_unit, list(values.values()))
    return unit.name, ", ".join(f"{k} {unit.text(v, digits)}" for k, v in values.items())


def column(values, kind_or_unit: str, length: str = "m", angle: str = "rad", digits: int = SIGNIFICANT):
    """``(texts, unit)``: a column of values in its display unit (:func:`unit_for`), each shown by
    :func:`plain`; ``unit`` is the :class:`DisplayUnit` (its ``name`` goes into the header)."""
    unit = unit_for(kind_or_unit, values, length, angle)
    return [unit.text(v, digits) if _is_number(v) else ("-" if v is None else str(v)) for v in values], unit


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
