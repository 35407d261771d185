"""Kinematics: CasADi forward kinematics and AD Jacobians (:mod:`.symbolic`), the paper's
analytic error model (:mod:`.paper_model`), vectorized numpy closed form (:mod:`.vectorized`),
finite differences for checks (:mod:`.finite_diff`) and opt-in compiled C code (:mod:`.codegen`).

Names load on first use (:mod:`optcal.lazy`): ``matrix_to_rpy`` needs numpy only,
``kinematics_for`` loads CasADi.
"""
from ..lazy import lazy_exports

_EXPORTS = {
    "MEASURES": "optcal.kinematics.symbolic",
    "RobotKinematics": "optcal.kinematics.symbolic",
    "kinematics_for": "optcal.kinematics.symbolic",
    "rows_per_pose": "optcal.kinematics.symbolic",
    "scaled_jacobian": "optcal.kinematics.symbolic",
    "frame_matrix": "optcal.kinematics.transforms",
    "matrix_to_rpy": "optcal.kinematics.transforms",
    "rotation_angle": "optcal.kinematics.transforms",
    "rotation_error": "optcal.kinematics.transforms",
    "rpy_to_matrix": "optcal.kinematics.transforms",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
