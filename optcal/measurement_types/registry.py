"""The measurement types by campaign ``type:`` name. Adding a type: its module and one line here."""
from __future__ import annotations

import importlib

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
    return bool(getattr(measure_type(name), "has_rotation", False))


def measure_type(name: str):
    """The :class:`~optcal.measurement_types.base.MeasureType` registered as ``name`` (KeyError if none)."""
    if name not in _instances:
        module, cls = TYPES[name].split(":")
        _instances[name] = getattr(importlib.import_module(module), cls)()
    return _instances[name]
