"""Units a reader expects in accuracy tables and figures: mm or um, deg or mdeg, fixed decimals.

A group of values (one table column, one figure axis) is shown in one unit, chosen by
:mod:`optcal.report.units` from its largest magnitude: the larger unit (mm, deg) when that is at
least 1 there (:data:`~optcal.report.units.WHOLE_MM`, :data:`~optcal.report.units.WHOLE_DEG`),
else the smaller one (um, mdeg), with 3, 2 or 1 decimals for a largest magnitude below 10, below
100 or above; never e-notation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..report import units


@dataclass(frozen=True)
class DisplayUnit(units.DisplayUnit):
    """How one group of values is shown: a :class:`optcal.report.units.DisplayUnit` with fixed decimals.

    Attributes
    ----------
    name : str
        ``'mm'``, ``'um'``, ``'deg'`` or ``'mdeg'``.
    factor : float
        Shown value = internal value times ``factor``.
    decimals : int
    """

    decimals: int = 3

    def text(self, value) -> str:
        """``value`` (internal units) in this unit, fixed decimals (``-`` for None / non-finite)."""
        if value is None or not math.isfinite(value):
            return "-"
        text = f"{value * self.factor:.{self.decimals}f}"
        return text[1:] if text.startswith("-") and not text.strip("-0.") else text  # no "-0.000"


def _with_decimals(unit: units.DisplayUnit, values) -> DisplayUnit:
    v = np.abs(np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float))
    top = float(v.max()) * unit.factor if v.size else 0.0
    return DisplayUnit(unit.name, unit.factor, 3 if top < 10 else 2 if top < 100 else 1)


def length_unit(values, robot_length_unit: str) -> DisplayUnit:
    """Display unit of lengths ``values`` given in ``robot_length_unit`` (``'mm'`` or ``'m'``)."""
    return _with_decimals(units.length_unit(values, robot_length_unit, by="max", table=units.WHOLE_MM), values)


def angle_unit(values) -> DisplayUnit:
    """Display unit of angles ``values`` given in radians."""
    return _with_decimals(units.angle_unit(values, "rad", by="max", table=units.WHOLE_DEG), values)
