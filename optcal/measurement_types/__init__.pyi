"""Names of :mod:`optcal.measurement_types` for editors and type checkers; the same imports run
lazily at run time (:func:`optcal.lazy.stub_exports` reads this file)."""
from .base import (
    Block as Block, Entity as Entity, marker_entity as marker_entity, MeasureType as MeasureType,
    point_entity as point_entity,
)
from .registry import measure_type as measure_type, rotation_rows as rotation_rows, TYPES as TYPES
