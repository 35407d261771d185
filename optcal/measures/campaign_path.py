"""Whether a file is a campaign file, without loading the measurement types (``optcal identify``
and ``analyze`` decide with it which work module to load).

The data argument of ``identify`` and ``analyze`` is sniffed once, by :func:`data_is_campaign`:
a ``.yaml``/``.yml`` name is a campaign file or an error (never a CSV), so both commands give the
same one line for a YAML file that cannot be read (malformed, empty, duplicated keys), for a
robot file given as the data (the arguments swapped) and for a YAML file without ``blocks:``.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import ProblemError, where
from ..io_yaml import safe_load_yaml

KIND = "campaign file"
YAML_SUFFIXES = (".yaml", ".yml")
ROBOT_KEYS = ("joints", "convention")
"""Top-level keys of a robot YAML file (a robot file given as the data: the arguments swapped)."""


def is_campaign_path(path) -> bool:
    """True for a ``.yaml``/``.yml`` file whose top level has ``blocks:``."""
    p = Path(path)
    if p.suffix.lower() not in YAML_SUFFIXES or not p.is_file():
        return False
    try:
        data = safe_load_yaml(p, KIND, ProblemError)
    except Exception:
        return False
    return isinstance(data, dict) and "blocks" in data


def data_is_campaign(path) -> bool:
    """Whether the data argument ``path`` is a campaign file (False: a measurement CSV to read).

    Raises
    ------
    ProblemError
        A ``.yaml``/``.yml`` name that is no campaign file, in one line naming it: unreadable or
        malformed YAML (its line), a robot file (the arguments swapped), no top-level ``blocks:``.
    """
    if path is None or Path(path).suffix.lower() not in YAML_SUFFIXES:
        return False
    data = safe_load_yaml(path, KIND, ProblemError)  # unreadable, malformed, FIFO, device: one line
    if isinstance(data, dict) and "blocks" in data:
        return True
    if isinstance(data, dict) and any(k in data for k in ROBOT_KEYS):
        raise ProblemError(f"{where(KIND, path)}: looks like a robot file, not a campaign file or a measurement "
                           f"CSV; are the arguments swapped? (the robot file comes first, then the data)")
    what = "an empty file" if data is None else f"a top-level {type(data).__name__}" if not isinstance(
        data, dict) else "a mapping without 'blocks:'"
    raise ProblemError(f"{where(KIND, path)}: not a campaign file ({what}; a campaign is a .yaml/.yml file "
                       f"with 'blocks:', a list of measurement blocks)")
