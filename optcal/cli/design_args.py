"""Options of ``optcal design`` (:mod:`optcal.cli.design` does the work): help text and arguments,
importable without the numerics so ``optcal design --help`` starts fast."""
from __future__ import annotations

from .arguments import add_robot_argument

HELP = "select calibration poses maximising an observability index (O1..O5)"
DEFAULT_CANDIDATES = 10000
DEFAULT_RANDOM_SETS = 25


def add_arguments(parser) -> None:
    parser.set_defaults(_inputs=("robot", "poses"))  # the files the output must not be (io_atomic)
    add_robot_argument(parser)
    parser.add_argument("--count", metavar="N", help="number of poses to select (required)")
    parser.add_argument("--candidates", metavar="M",
                        help=f"number of random candidate poses within the limits (default {DEFAULT_CANDIDATES})")
    parser.add_argument("--poses", metavar="CSV", help="candidate poses from a pose file (q1..qN, robot units) "
                                                       "instead of random ones")
    parser.add_argument("--index", default="O1", help="observability index to maximise, O1 to O5 (default O1)")
    parser.add_argument("--measure", default="position", help="position (default) or pose")
    parser.add_argument("--seed", default="0", help="random seed (default 0)")
    parser.add_argument("--margin", default="0", metavar="F",
                        help="keep the fraction F of each joint range clear at both ends (0 <= F < 0.5)")
    parser.add_argument("--reach", nargs=2, metavar=("MIN", "MAX"),
                        help="keep candidates whose tool point is MIN..MAX from the base (length unit)")
    parser.add_argument("--box", nargs=6, metavar=("XMIN", "YMIN", "ZMIN", "XMAX", "YMAX", "ZMAX"),
                        help="keep candidates whose tool point lies in this box (measurement frame)")
    parser.add_argument("--random-sets", default=str(DEFAULT_RANDOM_SETS), metavar="K",
                        help=f"random pose sets for the baseline (default {DEFAULT_RANDOM_SETS})")
    parser.add_argument("--base", action="store_true", help="include base-frame parameters")
    parser.add_argument("--tool", action="store_true", help="include tool-frame parameters")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("-o", "--output", metavar="POSES.csv", help="pose file to write")
