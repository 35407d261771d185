"""Measurement data: :class:`MeasurementSet`, the SPEC CSV and explicit column mappings; URDF
chains (:mod:`.urdf`). Names load on first use (:mod:`optcal.lazy`)."""
from ..lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    **dict.fromkeys(("ColumnMapping", "load_mapping", "read_measurements_csv", "spec_mapping",
                     "write_measurements_csv"), ".csv_io"),
    **dict.fromkeys(("MeasurementSet", "simulate_measurements"), ".measurements"),
})
