"""Writing a calibrated robot in the form the ``-o`` name asks for (shared by identify and others).

* ``*.yaml``: optcal's robot file (DH/MDH, or ``convention: urdf`` for joint-origin robots);
* ``*.urdf``: the input URDF with only the calibrated joint origins changed
  (:func:`optcal.cli.export_urdf.write_into`); needs a URDF robot input (``ORIGINAL``).
"""
from __future__ import annotations

import warnings

from ..data.ur_description import dump_ur_kinematics, segments_from_dh, segments_from_urdf
from ..errors import DataError, OptcalWarning
from ..io_atomic import write_text_atomic
from ..model import save_robot
from ..model.robot_file import is_urdf_path
from .export_urdf import write_into


def check_calibrated_output(output, original) -> None:
    """Before any work: a ``.urdf`` output needs a URDF input (DataError otherwise)."""
    if is_urdf_path(output) and not is_urdf_path(original):
        raise DataError(f"option -o: '{output}' is a URDF, but the robot '{original}' is a robot YAML file; "
                        f"write a .yaml file (or export-urdf it)")


def write_calibrated(calibrated, output, original, header: str) -> dict | None:
    """Write ``calibrated``; returns the URDF export report (``None`` for YAML output).

    Parameters
    ----------
    calibrated : Robot
    output : str or Path
        ``-o``: ``.urdf`` / ``.xml`` writes into ``original``, anything else a robot YAML file.
    original : str or Path
        The robot file the user gave (a URDF when ``output`` is one).
    """
    if not is_urdf_path(output):
        save_robot(calibrated, output, header=header)
        return None
    check_calibrated_output(output, original)
    report = write_into(calibrated, original, output)
    for note in report["notes"]:
        warnings.warn(note, OptcalWarning, stacklevel=2)
    return report


def write_ur_kinematics(robot, original, path, hash_value=None, header: str | None = None) -> dict:
    """Write the UR description's calibration YAML of ``robot``; returns ``{segment: {x..yaw}}``.

    ``robot`` is a 6R standard-DH robot, or a joint-origin robot read from ``original`` (a UR URDF).
    The base and tool frames are not part of that file (a note says so when they are set).
    """
    if robot.convention == "urdf":
        segments = segments_from_urdf(robot, original)
    else:
        segments = segments_from_dh(robot)
    frames = [name for name, f in (("base", robot.base), ("tool", robot.tool))
              if f is not None and any(v != 0.0 for v in f.values())]
    if frames:
        warnings.warn(f"--ur-kinematics: the {' and '.join(frames)} frame(s) are not part of the UR calibration "
                      f"file and were not written to '{path}'", OptcalWarning, stacklevel=2)
    write_text_atomic(path, dump_ur_kinematics(segments, hash_value, header))
    return segments
