"""Options of ``optcal identify`` (:mod:`optcal.cli.identify` does the work): help text and arguments,
importable without the numerics so ``optcal identify --help`` starts fast."""
from __future__ import annotations

from ..problem.formulation import KINDS, LOSSES
from ..solvers.policy import DEFAULT_FORMULATION, solver_help
from ..solvers.builtin import BUILTIN
from .arguments import (add_identify_check_arguments, add_robot_argument,
                        add_ur_kinematics_argument)

HELP = "identify kinematic errors from measurements and write the calibrated robot file"
DEFAULT_SOLVER = None  # by formulation: optcal.solvers.policy.default_solver


def add_arguments(parser) -> None:
    # the files the outputs must not be, and the outputs checked before any work (io_atomic)
    parser.set_defaults(_inputs=("robot", "data", "mapping", "validate"), _outputs=("output", "ur_kinematics"))
    add_robot_argument(parser)
    parser.add_argument("data", help="measurement file (CSV, docs/spec.md section 3 or --mapping), or a campaign "
                                     "file (YAML)")
    parser.add_argument("more_data", nargs="*", metavar="MORE.csv",
                        help="with --sessions: further measurement files, one session each")
    parser.add_argument("--sessions", action="store_true",
                        help="one base frame (and tool, with --tool) per measurement file, one robot for all "
                             "(implies --base; --mapping: one file or one per measurement file, comma-separated)")
    parser.add_argument("--joint-side", default=None, metavar="SIDE[,SIDE...]",
                        help="with --sessions: motor or link, the joint encoders of every file or of each "
                             "(comma-separated): compliance acts on motor-side readings only (docs/sessions.md)")
    parser.add_argument("-o", "--output", required=True,
                        help="calibrated robot file to write (YAML, or .urdf: the input URDF with the calibrated "
                             "joint origins)")
    parser.add_argument("--measure", choices=("position", "pose"), default="position")
    parser.add_argument("--formulation", choices=KINDS, default=DEFAULT_FORMULATION)
    parser.add_argument("--solver", default=DEFAULT_SOLVER,
                        help=f"one of {', '.join(BUILTIN)} (default by formulation: {solver_help()})")
    parser.add_argument("--base", action="store_true", help="calibrate the base frame too")
    parser.add_argument("--tool", action="store_true", help="calibrate the tool frame too")
    parser.add_argument("--lambda", dest="lam", default=None,
                        help="Tikhonov weight (regularized, bounded): a number, gcv, lcurve, evidence (the default "
                             "of regularized: maximum marginal likelihood of the linearized model, frames only unless "
                             "a likelihood ratio test rejects them at 5 %%) or cv (k-fold cross-validated on the data: "
                             "the largest lambda within one paired standard error of the best, frames only unless it "
                             "beats them at 5 %%)")
    parser.add_argument("--prior", default=None, metavar="length=S,angle=A",
                        help="regularized: MAP with stated tolerances (standard deviations of the joint errors, "
                             "robot units); lambda = the noise variance")
    parser.add_argument("--bound", type=str, default=None,
                        help="bounded: one bound on every error, in the robot file's units")
    parser.add_argument("--bound-length", default=None, metavar="B",
                        help="bounded: the bound of the length errors (robot length unit; overrides --bound)")
    parser.add_argument("--bound-angle", default=None, metavar="B",
                        help="bounded: the bound of the angle errors (robot angle unit; overrides --bound)")
    parser.add_argument("--cv", default=None, metavar="loo|K",
                        help="also report the cross-validated held-out error: leave-one-out or K folds (the "
                             "whole fit, lambda and loss scale included, refitted on every training fold)")
    parser.add_argument("--limit-margin", default=None, metavar="M",
                        help="read data up to M beyond the joint limits (robot angle / length unit); the "
                             "calibrated file keeps the file's limits")
    parser.add_argument("--loss", choices=LOSSES, default="linear", help="robust loss (IRLS)")
    parser.add_argument("--loss-scale", type=str, default=None,
                        help="robust-loss scale, robot length unit (default: from the data, the 95 %% inlier "
                             "quantile of a first least-squares fit's pose residuals)")
    parser.add_argument("--max-iter", type=str, default="100", help="iteration limit (default 100)")
    parser.add_argument("--mapping", default=None, help="column mapping (YAML) for other CSV layouts")
    parser.add_argument("--keep", default=None, metavar="NAME,...",
                        help="parameters kept first when redundant ones are chosen (default: the "
                             "base/tool frames, then joints from the last to the first)")
    parser.add_argument("--keep-best", action="store_true",
                        help="write the calibrated file even when the fit is not trustworthy (status not "
                             "converged, or a start far off); the exit status is 3 all the same")
    parser.add_argument("--tool-link", default=None, metavar="LINK",
                        help="URDF output with --tool: the link that becomes the calibrated tool point (a new "
                             "fixed joint and link below the chain's tip, or an existing fixed child of the tip; "
                             "default <tip>_optcal_tool)")
    add_ur_kinematics_argument(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--report", default=None, metavar="DIR",
                        help="write DIR/report.md and DIR/figures/*.png: residuals before/after, the identified "
                             "values with their uncertainty, the uncertainty map, validation errors")
    add_identify_check_arguments(parser)
