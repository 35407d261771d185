"""Robot description: frozen :class:`Robot` (DH/MDH or joint-origin URDF), robot files, and the
:class:`ParameterLayout`. Names load on first use (:mod:`optcal.lazy`)."""
from ..lazy import lazy_exports

_EXPORTS = {
    "BASE_NAMES": "optcal.model.layout",
    "TOOL_NAMES": "optcal.model.layout",
    "ParameterLayout": "optcal.model.layout",
    "is_angle": "optcal.model.layout",
    "kinematic_names": "optcal.model.layout",
    "kinematic_vector": "optcal.model.layout",
    "offset_names": "optcal.model.layout",
    "robot_from_kinematic": "optcal.model.layout",
    "split_name": "optcal.model.layout",
    "Frame": "optcal.model.robot",
    "Joint": "optcal.model.robot",
    "Robot": "optcal.model.robot",
    "dump_robot": "optcal.model.robot_file",
    "load_robot": "optcal.model.robot_file",
    "parse_robot": "optcal.model.robot_file",
    "robot_to_dict": "optcal.model.robot_file",
    "save_robot": "optcal.model.robot_file",
    "OriginJoint": "optcal.model.urdf_robot",
    "robot_from_urdf": "optcal.model.urdf_robot",
    "to_dh": "optcal.model.urdf_robot",
    "to_joint_origin": "optcal.model.urdf_robot",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
