"""Universal Robots controller calibration files (``calibration.conf``): reading and validation.

Section ``[mounting]`` holds the factory kinematic calibration as corrections of the nominal
standard-DH table (``delta_theta``, ``delta_a``, ``delta_d``, ``delta_alpha``: one list of
numbers per key, one number per joint, metres and radians); how they are applied is
:mod:`optcal.data.ur_calibration`.
"""
from __future__ import annotations

import re
import warnings
from dataclasses import dataclass

from ..checks import integer_text, number_text, show
from ..errors import DataError, OptcalWarning, where
from ..io_read import read_text

KIND = "UR calibration file"
SECTION = "mounting"
KEYS = ("delta_theta", "delta_a", "delta_d", "delta_alpha")

_SECTION_RE = re.compile(r"^\s*\[\s*([^\]=]*?)\s*\]\s*$")
_KEY_RE = re.compile(r"^\s*([A-Za-z_][\w.\-]*)\s*=\s*(.*?)\s*$")


@dataclass(frozen=True)
class URCalibration:
    """The ``[mounting]`` deltas of one controller calibration file (metres, radians).

    Attributes
    ----------
    path : str
    delta_theta, delta_a, delta_d, delta_alpha : tuple of float, shape ``(n_joints,)``
    status : int or None
        ``calibration_status`` when present (2 = linearised).
    lines : dict
        1-based line number of each key (for messages).
    """

    path: str
    delta_theta: tuple[float, ...]
    delta_a: tuple[float, ...]
    delta_d: tuple[float, ...]
    delta_alpha: tuple[float, ...]
    status: int | None
    lines: dict

    @property
    def n_joints(self) -> int:
        return len(self.delta_theta)


MAX_DELTA = 1e4
"""Largest magnitude of a delta (m or rad). Real deltas of nearly parallel UR links reach hundreds
of metres (robot B: ``d2 = +303 m``); 1e4 leaves room and keeps the raw model finite."""
MAX_BYTES = 2**20
"""Largest calibration file read (1 MiB; a real one is about 1 KiB)."""


def _loc(path, line=None, key=None) -> str:
    return where(KIND, path, line=line, field=key)


def _parse_list(value: str, path, line: int, key: str) -> tuple[float, ...]:
    """The numbers of ``key = [v1, v2, ...]``, each finite and of magnitude <= :data:`MAX_DELTA`."""
    if not value.startswith("["):
        raise DataError(f"{_loc(path, line, key)}: expected a list '[v1, v2, ...]', got {show(value)}")
    if not value.endswith("]"):
        raise DataError(f"{_loc(path, line, key)}: list is not closed with ']' (truncated file?)")
    body = value[1:-1].strip()
    if not body:
        raise DataError(f"{_loc(path, line, key)}: empty list")
    return tuple(number_text(item, _loc(path, line, f"{key}[{k}]"), DataError, max_abs=MAX_DELTA)
                 for k, item in enumerate(body.split(","), start=1))


def parse_ur_calibration(text: str, path="<calibration.conf>") -> URCalibration:
    """Parse the text of a controller ``calibration.conf``.

    Other sections and other keys of ``[mounting]`` are ignored; ``#`` starts a comment.

    Raises
    ------
    DataError
        One line naming the file and the line/field: missing section or key, duplicated key,
        malformed line, unterminated list (truncated file), non-numeric or non-finite value,
        lists of different lengths.
    """
    section = None
    seen_mounting = False
    values: dict[str, tuple[float, ...]] = {}
    lines: dict[str, int] = {}
    status = None
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].rstrip()
        if not line.strip() or line.lstrip().startswith(";"):
            continue
        m = _SECTION_RE.match(line)
        if m:
            section = m.group(1)
            if section == SECTION:
                if seen_mounting:
                    raise DataError(f"{_loc(path, n)}: section [{SECTION}] appears twice")
                seen_mounting = True
            continue
        if section != SECTION:
            continue
        m = _KEY_RE.match(line)
        if not m:
            raise DataError(f"{_loc(path, n)}: malformed line {raw.strip()!r} (expected 'key = value')")
        key, value = m.group(1), m.group(2)
        if key in lines:
            raise DataError(f"{_loc(path, n, key)}: duplicated key (first on line {lines[key]})")
        lines[key] = n
        if key in KEYS:
            values[key] = _parse_list(value, path, n, key)
        elif key == "calibration_status":
            status = integer_text(value, _loc(path, n, key), DataError)
    if not seen_mounting:
        raise DataError(f"{_loc(path)}: missing section [{SECTION}]")
    for key in KEYS:
        if key not in values:
            raise DataError(f"{_loc(path, key=key)}: missing in section [{SECTION}]")
    n_ref = len(values[KEYS[0]])
    for key in KEYS[1:]:
        if len(values[key]) != n_ref:
            raise DataError(f"{_loc(path, lines[key], key)}: {len(values[key])} values, but "
                            f"{KEYS[0]} has {n_ref} (one per joint)")
    if status is not None and status != 2:
        warnings.warn(f"{_loc(path, lines['calibration_status'], 'calibration_status')}: {status} "
                      f"(2 = linearised); the deltas may not be a finished calibration",
                      OptcalWarning, stacklevel=2)
    return URCalibration(str(path), values["delta_theta"], values["delta_a"], values["delta_d"],
                         values["delta_alpha"], status, dict(lines))


def read_ur_calibration(path) -> URCalibration:
    """Read a controller ``calibration.conf`` (see :func:`parse_ur_calibration`)."""
    return parse_ur_calibration(read_text(path, KIND, limit=MAX_BYTES), path)
