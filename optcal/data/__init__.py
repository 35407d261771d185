"""Measurement data: :class:`MeasurementSet`, the SPEC CSV and explicit column mappings; URDF
chains (:mod:`.urdf`). Names load on first use (:mod:`optcal.lazy`)."""
from ..lazy import lazy_exports

_EXPORTS = {
    "ColumnMapping": "optcal.data.csv_io",
    "load_mapping": "optcal.data.csv_io",
    "read_measurements_csv": "optcal.data.csv_io",
    "spec_mapping": "optcal.data.csv_io",
    "write_measurements_csv": "optcal.data.csv_io",
    "MeasurementSet": "optcal.data.measurements",
    "simulate_measurements": "optcal.data.measurements",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
