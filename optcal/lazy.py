"""Package re-exports imported on first use (PEP 562), so that importing a package, or one of
its light submodules, loads none of the heavy ones."""
from __future__ import annotations

import importlib


def lazy_exports(package: str, exports: dict, namespace: dict):
    """``(__getattr__, __dir__)`` of a package whose names ``exports`` (name -> module) are
    imported on first access and then cached in its ``namespace`` (its ``globals()``)."""
    names = sorted(namespace.get("__all__") or exports)

    def __getattr__(name):
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__():
        return names

    return __getattr__, __dir__
