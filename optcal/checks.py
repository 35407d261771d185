"""The one set of input checkers: numbers, integers, counts, choices, strings, lists and mappings.

Every checker returns the checked value or raises the given error class (an
:class:`~optcal.errors.OptcalError`, exit status 2) with ONE line: the location (``loc``,
shaped by :func:`optcal.errors.where`), a colon and what was expected, e.g.
``problem file 'p.yaml', field 'noise.joint.sigma': expected a number >= 0, got -1``.

* module functions take a location string: :func:`finite_number`, :func:`check_count` (bounded
  integers of command options and file fields, :mod:`optcal.limits`);
* :class:`Checks` binds the file kind, path and error class of one file (robot files, problem
  files, mappings, solver options) and takes field names.
"""
from __future__ import annotations

import math
import re

from .errors import OptcalError, where
from .limits import MAX_VALUE

MAX_ABS = MAX_VALUE
"""Default largest magnitude of a number in an input file (its units), :data:`optcal.limits.MAX_VALUE`."""

_EXPONENT_LITERAL = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")  # YAML 1.1 reads 1e-3 as a string


def show(value) -> str:
    """``repr(value)`` for a one-line message, cut at 60 characters."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def finite_number(value, loc: str, err=OptcalError, *, max_abs: float = MAX_ABS) -> float:
    """A finite real number of magnitude <= ``max_abs``, or ``err`` naming ``loc``.

    Exponent literals without a dot (``1e-3``), which YAML 1.1 reads as strings, are accepted.
    """
    if isinstance(value, str) and _EXPONENT_LITERAL.fullmatch(value.strip()):
        value = float(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise err(f"{loc}: expected a finite number, got {show(value)}")
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise err(f"{loc}: expected a finite number, got {show(value)}")
    if abs(v) > max_abs:
        raise err(f"{loc}: |{v:g}| is larger than {max_abs:g}; check the units")
    return v


def check_count(value: int, name: str, maximum: int, err, minimum: int = 1) -> int:
    """``value`` when ``minimum <= value <= maximum``, else ``err`` naming option ``name`` and
    the bounds (counts of command options, :mod:`optcal.limits`)."""
    if not minimum <= value <= maximum:
        raise err(f"option {name}: expected an integer from {minimum} to {maximum}, got {value}")
    return value


def option_number(text, option: str, *, integer: bool = False, positive: bool = False, minimum=None,
                  maximum=None, max_abs: float | None = None, err=None):
    """The value of a command option (``text`` as typed), or ``err`` (default ProblemError) naming
    ``option --name``: an integer or a finite number, optionally > 0, within
    ``[minimum, maximum]`` and of magnitude <= ``max_abs``."""
    if err is None:
        from .errors import ProblemError as err
    loc = f"option {option}"
    try:
        v = int(text) if integer else float(text)
    except (TypeError, ValueError):
        raise err(f"{loc}: expected {'an integer' if integer else 'a number'}, got {text!r}") from None
    if not math.isfinite(v) or (positive and v <= 0):
        raise err(f"{loc}: expected a {'positive ' if positive else ''}finite number, got {text!r}")
    if max_abs is not None and abs(v) > max_abs:
        raise err(f"{loc}: |{v:g}| is larger than {max_abs:g}")
    if minimum is not None and v < minimum:
        raise err(f"{loc}: expected at least {minimum}, got {text!r}")
    if maximum is not None and v > maximum:
        raise err(f"{loc}: expected at most {maximum}, got {text!r}")
    return v


class Checks:
    """The checkers of one input: ``Checks("problem file", path, ProblemError).number(v, "iterations")``.

    Parameters
    ----------
    kind : str
        What the input is (``"problem file"``, ``"robot file"``, ``"solver option"``).
    path : str or Path, optional
        Its path as the user gave it.
    err : type
        The OptcalError subclass raised.
    """

    def __init__(self, kind: str, path=None, err=OptcalError):
        self.kind = kind
        self.path = path
        self.err = err

    def loc(self, fieldname=None) -> str:
        """The location prefix of ``fieldname`` (:func:`optcal.errors.where`)."""
        return where(self.kind, self.path, field=fieldname)

    def fail(self, fieldname, msg):
        """Raise the error: ``<location of fieldname>: msg``."""
        raise self.err(f"{self.loc(fieldname)}: {msg}")

    def mapping(self, value, fieldname, allowed, required=()) -> dict:
        """A mapping whose keys are among ``allowed`` and include ``required``."""
        if not isinstance(value, dict):
            self.fail(fieldname, f"expected a mapping, got {show(value)}")
        for key in value:
            if key not in allowed:
                self.fail(join(fieldname, text(key)), f"unknown key (allowed: {', '.join(allowed)})")
        for key in required:
            if key not in value:
                self.fail(join(fieldname, key), "missing")
        return value

    def number(self, value, fieldname, *, lo=None, lo_open=False, hi=None, max_abs: float = MAX_ABS) -> float:
        """A finite number of magnitude <= ``max_abs`` within ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
            self.fail(fieldname, f"expected a finite number, got {show(value)}")
        v = float(value)
        if abs(v) > max_abs:
            self.fail(fieldname, f"|{v:g}| is larger than {max_abs:g}; check the units")
        if lo is not None and (v <= lo if lo_open else v < lo):
            self.fail(fieldname, f"expected a number {'>' if lo_open else '>='} {lo:g}, got {show(value)}")
        if hi is not None and v > hi:
            self.fail(fieldname, f"expected a number <= {hi:g}, got {show(value)}")
        return v

    def positive(self, value, fieldname) -> float:
        """A finite number > 0."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            self.fail(fieldname, f"expected a positive number, got {value!r}")
        return float(value)

    def integer(self, value, fieldname, *, lo=None, hi=None) -> int:
        """An integer (not a bool) within ``[lo, hi]``."""
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(fieldname, f"expected an integer, got {show(value)}")
        if lo is not None and value < lo:
            self.fail(fieldname, f"expected an integer >= {lo}, got {value}")
        if hi is not None and value > hi:
            self.fail(fieldname, f"expected an integer <= {hi}, got {value}")
        return int(value)

    def boolean(self, value, fieldname) -> bool:
        """``true`` or ``false``."""
        if not isinstance(value, bool):
            self.fail(fieldname, f"expected true or false, got {show(value)}")
        return value

    def choice(self, value, fieldname, allowed):
        """One of the strings ``allowed``."""
        if not isinstance(value, str) or value not in allowed:
            self.fail(fieldname, f"expected one of {', '.join(allowed)}, got {show(value)}")
        return value

    def string(self, value, fieldname) -> str:
        """A non-empty single-line string (stripped)."""
        if not isinstance(value, str) or not value.strip() or not value.strip().isprintable():
            self.fail(fieldname, f"expected a non-empty single-line string, got {show(value)}")
        return value.strip()

    def items(self, value, fieldname, *, maximum: int, what: str = "values", nonempty: bool = True) -> list:
        """A list (or tuple) of at most ``maximum`` entries (at least one with ``nonempty``)."""
        if not isinstance(value, (list, tuple)) or (nonempty and not value):
            self.fail(fieldname, f"expected a {'non-empty ' if nonempty else ''}list of {what}, got {show(value)}")
        if len(value) > maximum:
            self.fail(fieldname, f"{len(value)} entries, at most {maximum}")
        return list(value)


def text(key) -> str:
    """A key or name for a one-line message: itself when printable, else its repr."""
    return key if isinstance(key, str) and key.isprintable() else repr(key)


def join(prefix, key) -> str:
    """Dotted field name ``prefix.key`` (``key`` alone without a prefix)."""
    return f"{prefix}.{key}" if prefix else key
