"""Plain JSON data: the one sanitizer every ``results.json``, journal record and ``--json``
object goes through."""
from __future__ import annotations

import math
import sys


def to_jsonable(obj):
    """``obj`` as plain JSON types.

    Mappings become dicts with str keys, tuples / lists / arrays lists, numpy scalars Python
    numbers (``np.bool_`` a bool), and every non-finite float None (JSON ``null``: optcal's
    "not a finite number"). Anything else is returned as it is.

    numpy is not imported here (``optcal --help`` stays light): when it is not loaded, no value
    can be a numpy one.
    """
    kind = type(obj)
    if kind is float:  # the common cases first (a study record holds thousands of floats)
        return obj if math.isfinite(obj) else None
    if kind is str or kind is int or obj is None:
        return obj
    if kind is list and all(type(v) is float and math.isfinite(v) for v in obj):
        return list(obj)
    np = sys.modules.get("numpy")
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if np is not None and isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, bool) or (np is not None and isinstance(obj, np.bool_)):
        return bool(obj)
    if isinstance(obj, int) or (np is not None and isinstance(obj, np.integer)):
        return int(obj)
    if isinstance(obj, float) or (np is not None and isinstance(obj, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj
