"""``optcal export-urdf ROBOT.yaml -o robot.urdf [--json]``: a robot file as a URDF chain.

The URDF is read back by optcal's own URDF chain reader and its forward kinematics compared
with the model's at random joint vectors before anything is written.
"""
from __future__ import annotations

from ..data.urdf import parse_urdf_chain, robot_to_urdf, urdf_difference
from ..errors import DataError
from ..io_atomic import write_text_atomic
from ..model import load_robot
from .common import print_json

HELP = "export a robot file (e.g. a calibrated one) as a URDF chain of joint origins and axes"

POSITION_TOL_M = 1e-9
"""Required agreement of the URDF chain with the model, metres."""


def add_arguments(parser) -> None:
    parser.set_defaults(_inputs=("robot",))  # the files the output must not be (io_atomic)
    parser.add_argument("robot", help="robot file (YAML)")
    parser.add_argument("-o", "--output", required=True, help="URDF file to write")
    parser.add_argument("--name", default=None, help="URDF robot name (default: the robot's name)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args) -> int:
    robot = load_robot(args.robot)
    text = robot_to_urdf(robot, args.name)
    chain = parse_urdf_chain(text, args.output, "base_link", "tool0" if robot.tool is not None else "flange")
    dpos, drot = urdf_difference(robot, chain)
    if dpos * robot.meters_per_length_unit > POSITION_TOL_M or drot > 1e-9:
        raise DataError(f"robot file '{args.robot}': the URDF chain differs from the model by {dpos:.3g} "
                        f"{robot.length_unit} / {drot:.3g} rad (not written)")
    write_text_atomic(args.output, text)
    report = {"robot": robot.name, "output": str(args.output), "base_link": chain.base_link,
              "tip_link": chain.tip_link, "joints": [j.name for j in chain.moving],
              "max_position_diff": dpos, "max_rotation_diff": drot * robot.angle_factor,
              "units": {"length": robot.length_unit, "angle": robot.angle_unit}}
    if args.json:
        print_json(report)
    else:
        print(f"{robot.name}: wrote {args.output} ({len(report['joints'])} joints, {chain.base_link} -> "
              f"{chain.tip_link}, lengths in metres); URDF chain vs model: {dpos:.3g} {robot.length_unit}, "
              f"{report['max_rotation_diff']:.3g} {robot.angle_unit}")
    return 0
