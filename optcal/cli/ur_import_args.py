"""Options of ``optcal ur-import`` (:mod:`optcal.cli.ur_import` does the work), importable
without CasADi so ``optcal ur-import --help`` starts fast."""
from __future__ import annotations

from .arguments import add_ur_kinematics_argument

HELP = "import a Universal Robots calibration.conf as an equivalent, well-conditioned robot file"


def add_arguments(parser) -> None:
    # the files the outputs must not be, and the outputs checked before any work (io_atomic)
    parser.set_defaults(_inputs=("calibration", "nominal"), _outputs=("output", "ur_kinematics"))
    parser.add_argument("calibration", help="controller calibration.conf ([mounting] section)")
    parser.add_argument("--nominal", required=True, help="nominal robot file (standard DH, e.g. yaml_robots/ur10e.yaml)")
    parser.add_argument("-o", "--output", required=True, help="calibrated robot file to write (YAML)")
    parser.add_argument("--samples", type=int, default=1000, help="random joint vectors for the check (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random joint vectors (default 0)")
    add_ur_kinematics_argument(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
