"""``distance``: the known distance of two named fixed points (a socket pair, a ballbar),
``r = ||c_a - c_b|| - length`` (1 row, one observation), weighted by ``1/sigma``.

Fields: ``between: [a, b]`` (points of ``pivot`` blocks), ``length``, ``sigma``. A distance is
what gives a pivot campaign its length scale.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..checks import show
from .base import MeasureType, point_entity
from ..data.csv_io import LENGTH_UNITS


class DistanceType(MeasureType):
    name = "distance"
    needs_joints = False
    fields = ("between", "length")
    required = ("between", "length")
    refers = "between"

    def check(self, spec, at):
        b = spec["between"]
        if not isinstance(b, list) or len(b) != 2 or not all(isinstance(x, str) for x in b) or b[0] == b[1]:
            at.fail("between", f"expected two different point names, got {show(b)}")
        return {**spec, "length": at.number(spec["length"], "length", positive=True)}

    def rows(self, spec) -> int:
        return 1

    def entities(self, spec):
        return [point_entity(str(n)) for n in spec["between"]]

    def residual(self, T, nu, y, spec):
        d = nu[0:3] - nu[3:6]
        return ca.sqrt(ca.dot(d, d)) - y[0]

    def read(self, table, spec, robot):
        unit = spec.get("unit")
        factor = 1.0 if unit is None else LENGTH_UNITS[unit] / robot.meters_per_length_unit
        return None, np.array([[float(spec["length"]) * factor]]), np.ones((1, 1), dtype=bool)
