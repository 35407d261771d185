"""The measurement types by campaign ``type:`` name. Adding a type: its module and one line here
(and its name in the ``TYPE_CHECKING`` import below).

A type's module is imported when a block first asks for it (a CSV identify loads ``position``
alone); editors and type checkers follow the ``TYPE_CHECKING`` import, which a test keeps equal
to :data:`TYPES`.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # every module of TYPES, for editors and type checkers (at run time: on first use)
    from . import distance, markers, pivot, plane, pose, position  # noqa: F401
    from .base import MeasureType

TYPES = {
    "position": "optcal.measurement_types.position:PositionType",
    "pose": "optcal.measurement_types.pose:PoseType",
    "pivot": "optcal.measurement_types.pivot:PivotType",
    "distance": "optcal.measurement_types.distance:DistanceType",
    "plane": "optcal.measurement_types.plane:PlaneType",
    "markers": "optcal.measurement_types.markers:MarkersType",
}

_instances: dict = {}


def rotation_rows(name: str) -> bool:
    """Whether observations of type ``name`` carry rotation rows (a pose), without a string branch
    in the caller."""
    return measure_type(name).has_rotation


def measure_type(name: str) -> MeasureType:
    """The :class:`~optcal.measurement_types.base.MeasureType` registered as ``name`` (KeyError if none)."""
    if name not in _instances:
        module, cls = TYPES[name].split(":")
        _instances[name] = getattr(importlib.import_module(module), cls)()
    return _instances[name]
