"""Robot description: frozen :class:`Robot` (DH/MDH or joint-origin URDF), robot files, its
kinematic vector (:mod:`.kinematic_vector`) and the :class:`ParameterLayout`."""
from .kinematic_vector import (BASE_NAMES, TOOL_NAMES, is_angle, kinematic_names, kinematic_slices,
                               kinematic_vector, offset_names, robot_from_kinematic, split_name)
from .layout import ParameterLayout
from .robot import Frame, Joint, Robot
from .robot_file import dump_robot, load_robot, parse_robot, robot_to_dict, save_robot
from .urdf_robot import OriginJoint, robot_from_urdf, to_dh, to_joint_origin

__all__ = ["BASE_NAMES", "TOOL_NAMES", "Frame", "Joint", "ParameterLayout", "Robot", "dump_robot",
           "is_angle", "kinematic_names", "kinematic_slices", "kinematic_vector", "load_robot", "parse_robot",
           "robot_from_kinematic", "robot_to_dict", "save_robot", "split_name",
           "OriginJoint", "offset_names", "robot_from_urdf", "to_dh", "to_joint_origin"]
