"""Writing a calibrated robot in the form the ``-o`` name asks for (shared by identify and others).

* ``*.yaml``: optcal's robot file (DH/MDH, or ``convention: urdf`` for joint-origin robots);
* ``*.urdf``: the input URDF with only the calibrated joint origins changed
  (:func:`optcal.cli.export_urdf.write_into`); needs a URDF robot input (``ORIGINAL``).
"""
from __future__ import annotations

import warnings

from ..errors import DataError, OptcalWarning
from ..model import save_robot
from ..model.robot_file import is_urdf_path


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
    if not is_urdf_path(original):
        raise DataError(f"option -o: '{output}' is a URDF, but the robot '{original}' is a robot YAML file; "
                        f"write a .yaml file (or export-urdf it)")
    from .export_urdf import write_into

    report = write_into(calibrated, original, output)
    for note in report["notes"]:
        warnings.warn(note, OptcalWarning, stacklevel=2)
    return report
