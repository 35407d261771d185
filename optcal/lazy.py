"""Lazy package attributes (PEP 562): optcal's one mechanism for a fast start.

A package ``__init__`` lists its public names and the submodule that defines each; a name's
submodule is imported on first use, so ``import optcal.kinematics`` (or ``from optcal.model
import Robot``) loads only what that name needs: CasADi, scipy and matplotlib are loaded by the
modules that use them, never by a package ``__init__``. The command line's other half is its
command table (:data:`optcal.cli.COMMANDS`: only the command being run is imported).

Usage in a package ``__init__``::

    __getattr__, __dir__, __all__ = lazy_exports(__name__, {"Robot": ".robot", ...})

A module can forward names the same way (absolute module paths), as
:mod:`optcal.kinematics.transforms` does for its CasADi twins.
"""
from __future__ import annotations

import importlib


def lazy_exports(package: str, exports: dict[str, str]):
    """``(__getattr__, __dir__, __all__)`` of a package (or module) ``package`` whose ``exports``
    (name -> module, relative to ``package`` like ``'.robot'``, or absolute) load on first use; a
    loaded name is cached in ``package``'s namespace."""
    names = sorted(exports)

    def __getattr__(name):
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        setattr(importlib.import_module(package), name, value)
        return value

    def __dir__():
        return sorted({*names, *vars(importlib.import_module(package))})

    return __getattr__, __dir__, names
