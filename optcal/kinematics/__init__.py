"""Kinematics: CasADi forward kinematics and AD Jacobians (:mod:`.symbolic`), the paper's
analytic error model (:mod:`.paper_model`), vectorized numpy closed form (:mod:`.vectorized`),
finite differences for checks (:mod:`.finite_diff`) and opt-in compiled C code (:mod:`.codegen`).

The names below are loaded on first use (PEP 562): ``from optcal.kinematics import
matrix_to_rpy`` loads numpy only, ``kinematics_for`` loads CasADi. Submodules are imported as
usual (``from optcal.kinematics import vectorized``).
"""
import importlib

_EXPORTS = {
    "MEASURES": ".symbolic",
    "RobotKinematics": ".symbolic",
    "kinematics_for": ".symbolic",
    "rows_per_pose": ".symbolic",
    "scaled_jacobian": ".symbolic",
    "frame_matrix": ".transforms",
    "matrix_to_rpy": ".transforms",
    "rotation_angle": ".transforms",
    "rotation_error": ".transforms",
    "rpy_to_matrix": ".transforms",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted([*__all__, *globals()])
