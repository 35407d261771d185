"""Built CasADi Functions kept on disk, keyed by what builds them, so that a later process loads
them instead of building their symbolic graph.

Building a robot's kinematic Functions (the SX forward kinematics, its AD Jacobian, common
subexpressions eliminated, the hoisted rewrite of :mod:`optcal.kinematics.hoist`) costs tens of
ms of every command's start-up, also when their compiled libraries are cached
(:mod:`optcal.kinematics.codegen`). :func:`cached_functions` serves them from the kernel cache
folder (:func:`optcal.kinematics.codegen.cache_dir`) instead:

* **The key** is everything the Functions are built from: a ``kind`` (what is asked, e.g. the
  per-pose residual), the builder's arguments as a canonical text (:func:`canonical`: every
  compared field of the robot's dataclasses, floats exactly), the source code of the modules that
  build them (:data:`SOURCES` and the caller's own, read once per process) and CasADi's version.
  Arguments that have no canonical text, or sources that cannot be read (an installation
  without them), are not cached (built every time).
* **An entry** ``KIND_KEY.kernel`` holds one header line (format, the full key, the SHA-256 of
  the rest) and the Functions' CasADi serializations (JSON). An entry that does not match its
  header (cut short by a full disk, damaged, another key with the same prefix) or does not
  deserialize is rebuilt and written anew; entries are written atomically (a reader never sees
  half an entry) and only after the builder returned (a builder checks what it builds).
* **An identity.** Every Function returned (built or read) gets the identity ``KIND KEY NAME``
  (:func:`optcal.kinematics.codegen.set_identity`): its compiled maps are found in the kernel
  index without generating their code. A deserialized SX Function has its original's
  algorithm, so it evaluates, and generates code, exactly as the built one (tests).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import sys
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from ..io_atomic import write_text_atomic
from .codegen import cache_dir, set_identity

FORMAT = "optcal-kernel-1"
SOURCES = ("optcal.kinematics", "optcal.model", "optcal.transforms")
"""Packages (every module in them) and modules whose source is part of every key: the
kinematics and the robot model they are built from."""


def canonical(value) -> str:
    """An exact, stable text of ``value``: dataclasses (their compared fields), tuples, lists,
    str, integers, bool, None and floats (``float.hex``). TypeError for anything else (not cached)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = ",".join(f"{f.name}={canonical(getattr(value, f.name))}" for f in dataclasses.fields(value)
                          if f.compare)
        return f"{type(value).__module__}.{type(value).__qualname__}({fields})"
    if isinstance(value, (tuple, list)):
        return "(" + ",".join(canonical(v) for v in value) + ")"
    if isinstance(value, bool) or value is None:
        return repr(value)
    if isinstance(value, (int, np.integer)):
        return repr(int(value))
    if isinstance(value, float):
        return value.hex()
    if isinstance(value, str):
        return repr(value)
    raise TypeError(f"no canonical text for {type(value).__name__}")


@lru_cache(maxsize=None)
def _digest(name: str) -> str:
    """SHA-256 of the source of module ``name`` (a package: of every module in its folder), once
    per process."""
    __import__(name)
    path = sys.modules[name].__file__
    folder, base = os.path.split(path)
    files = sorted(f for f in os.listdir(folder) if f.endswith(".py")) if base == "__init__.py" else [base]
    h = hashlib.sha256()
    for f in files:
        with open(os.path.join(folder, f), "rb") as fh:
            h.update(f"{f}\n".encode() + fh.read())
    return h.hexdigest()


def sources_digest(modules: tuple[str, ...] = ()) -> str:
    """SHA-256 of the sources of :data:`SOURCES`, of ``modules`` and of this module, and of
    CasADi's version (each source read once per process)."""
    names = SOURCES + tuple(modules) + (__name__,)
    text = "\n".join([FORMAT, ca.__version__] + [f"{n} {_digest(n)}" for n in names])
    return hashlib.sha256(text.encode()).hexdigest()


def entry_path(kind: str, key: str) -> Path:
    """The cache file of the entry ``key`` of ``kind``."""
    return cache_dir() / f"{kind}_{key[:16]}.kernel"


def _read(path: Path, key: str) -> dict | None:
    try:
        with open(path, encoding="ascii") as fh:
            head, body = fh.readline().split(), fh.read()
        if head[:2] != [FORMAT, key] or head[2:] != [hashlib.sha256(body.encode()).hexdigest()]:
            return None
        return {name: ca.Function.deserialize(text) for name, text in json.loads(body).items()}
    except Exception:  # noqa: BLE001 - absent, cut short, damaged or not ours: built anew
        return None


def _write(path: Path, key: str, funs: dict) -> None:
    body = json.dumps({name: f.serialize() for name, f in funs.items()})
    try:
        write_text_atomic(path, f"{FORMAT} {key} {hashlib.sha256(body.encode()).hexdigest()}\n{body}")
    except Exception:  # noqa: BLE001 - an unwritable cache: built again next time
        pass


def cached_functions(kind: str, args: tuple, build, modules: tuple[str, ...] = ()) -> dict:
    """The Functions ``build()`` returns (``{name: casadi.Function}``, possibly empty), read from
    the kernel cache when an entry of ``kind`` for ``args`` exists (module docstring).

    Parameters
    ----------
    kind : str
        What is asked (a file-name-safe word); ``args`` and it determine ``build()``'s result.
    args : tuple
        The builder's arguments (:func:`canonical`).
    build : callable
        ``() -> {name: casadi.Function}``, called when no valid entry exists.
    modules : tuple of str
        Modules, besides :data:`SOURCES`, whose code the builder runs (part of the key).
    """
    try:
        key = hashlib.sha256("\n".join((kind, canonical(args), sources_digest(tuple(modules)))).encode()).hexdigest()
    except (TypeError, OSError, AttributeError):  # no canonical text, or sources not readable: not cached
        return build()
    path = entry_path(kind, key)
    funs = _read(path, key)
    if funs is None:
        funs = build()
        _write(path, key, funs)
    for name, fun in funs.items():
        set_identity(fun, f"{kind} {key} {name}")
    return funs
