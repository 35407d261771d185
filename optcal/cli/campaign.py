"""``optcal identify ROBOT CAMPAIGN.yaml`` and ``optcal analyze ROBOT CAMPAIGN.yaml``: campaigns of
several measurement blocks (:mod:`optcal.measures`) in one fit.

A positional data file ending ``.yaml``/``.yml`` whose top level has ``blocks:`` is a campaign
(:func:`optcal.measures.campaign.is_campaign_path`). ``identify`` fits the robot errors, the
calibrated frames and every block's nuisance unknowns together and writes the calibrated robot;
its JSON adds ``nuisance`` (name -> estimate), ``planes``, ``gauges`` (what the campaign cannot
see, in words) and ``blocks`` (residuals per block). ``analyze`` reports the same gauges, the
rank and the redundant entries without solving. Exit status 2 with one line for bad input,
including a campaign that determines none of the selected parameters (the line names the
gauges) and a block in the wrong unit; 3 when the calibration is not trustworthy, as for CSV data
(:mod:`optcal.cli.identify_trust`, :mod:`optcal.cli.campaign_trust`: not converged, a far-off
start, implausible joint errors, residuals far above the noise; the calibrated file is then
written only with ``--keep-best``). The JSON has the CSV JSON's ``converged``, ``residual``,
``time_s``, ``warnings``, ``written``, ``trusted`` and ``untrusted_reason``. Several measurement sessions (``session:`` on the blocks, or ``identify A.csv
B.csv --sessions``: :mod:`optcal.cli.sessions`) imply ``--base``; JSON adds ``sessions``
(:mod:`optcal.cli.session_output`) and the calibrated file holds the first session's frames.
"""
from __future__ import annotations

import argparse
import sys
import time
import warnings

from ..checks import option, option_integer
from ..data import read_measurements_csv
from ..errors import OptcalWarning, ProblemError, SolverError, where
from ..limits import MAX_ITERATIONS
from ..measurement_types.position import block_from_measurements
from ..measurement_types.registry import measure_type, rotation_rows
from ..measures.campaign import Campaign, load_campaign
from ..measures.campaign_path import data_is_campaign
from ..measures.fit import campaign_loss_scale, fit_campaign
from ..measures.problem import CampaignProblem
from ..measures.sessions import session_names
from ..measures.validation import down_weighted_rows, validate_on_campaign, write_residuals
from ..model import ParameterLayout
from ..problem.lambda_cv import edge_warning
from ..solvers.policy import default_solver
from ..solvers.registry import solver_class
from . import campaign_trust
from . import identify_trust as trust
from .identify_checks import noise_from_args, plausible_size
from .identify_fit import scale_from_fits, settings_from_args
from ..report.campaign_report import write_campaign_report
from .common import format_table, load_robot_arg, print_json
from .identify_report import check_report_output, report_inputs
from .robot_output import check_calibrated_output, urdf_options, write_calibrated
from .session_weights import fit_sessions
from .session_output import describe_data, has_sessions, header_note, session_json, session_table, source_text

NOT_FOR_CAMPAIGNS = (("mapping", "--mapping"), ("ur_kinematics", "--ur-kinematics"), ("keep", "--keep"),
                     ("prior", "--prior"), ("cv", "--cv"))
CAMPAIGN_DEFAULT_LAMBDA = "gcv"
"""``--lambda`` of a campaign's regularized formulation when none is given (``cv`` folds rows of
one measurement set; a campaign's GCV works on all its blocks at once)."""


def campaign_formulation(args, layout):
    """The :class:`~optcal.problem.Formulation` of the options for a campaign (as for CSV data:
    :func:`optcal.cli.identify_fit.settings_from_args`), and whether the loss scale comes from the data."""
    lam = args.lam
    if args.formulation == "regularized" and lam in (None, "cv", "evidence"):
        if lam is not None:
            raise ProblemError(f"{option('--lambda')}: {lam} works on the rows of one measurement file; a campaign "
                               f"takes a number, gcv (the default) or lcurve")
        lam = CAMPAIGN_DEFAULT_LAMBDA
    settings = settings_from_args(argparse.Namespace(**{**vars(args), "lam": lam}), layout, None, None, {}, None)
    return settings.formulation, settings.scale_from_data


def campaign_problem(args, robot, formulation="reduced", campaign=None) -> CampaignProblem:
    """The campaign problem of ``args.data`` (or of ``campaign``, already read) for the layout
    ``--base/--tool/--params/--fix`` select (several sessions: the base too)."""
    campaign = load_campaign(args.data, robot) if campaign is None else campaign
    several = len(session_names(campaign)) > 1
    layout = ParameterLayout.for_robot(robot, base=args.base or several, tool=args.tool).select(
        getattr(args, "params", "all"), getattr(args, "fix", None))
    problem = CampaignProblem(layout, campaign, formulation)
    campaign_trust.check_units(problem)
    if not any(k < layout.n for k in problem.gauges.kept):
        raise ProblemError(f"{where('campaign file', args.data)}: the campaign determines none of the selected parameters "
                           f"({'; '.join(problem.gauges.words) or 'no data'})")
    return problem


def _analysis(problem) -> dict:
    g = problem.gauges
    return {"rank": int(g.rank), "identifiable": [problem.names[k] for k in g.kept],
            "redundant": g.redundant, "gauges": g.words,
            "robot_redundancies": g.robot_redundancies, "nuisance_names": list(problem.nuisance_names)}


def _problem_with_scale(args, robot, formulation, campaign, solver, max_iter):
    """The campaign problem; a robust loss without ``--loss-scale`` takes its scale from a linear
    fit's observation norms (:func:`optcal.measures.fit.campaign_loss_scale`), then from each robust
    fit's, until it changes by less than 10 % (:func:`optcal.cli.identify_fit.scale_from_fits`)."""
    def scale_of(current):
        problem = campaign_problem(args, robot, current, campaign)
        return campaign_loss_scale(problem, fit_campaign(problem, solver, {"max_iter": max_iter}).x)

    current, scale, _ = scale_from_fits(formulation, scale_of)
    return campaign_problem(args, robot, current, campaign), scale


def run_identify(args, read=None) -> int:
    """Fit the campaign file ``args.data`` (or the campaign ``read(args, robot)`` builds)."""
    for attr, name in NOT_FOR_CAMPAIGNS:
        if not (read is not None and attr == "mapping") and getattr(args, attr, None) not in (None, False):
            raise ProblemError(f"{option(name)}: not available with a campaign file or --sessions ({args.data})")
    check_calibrated_output(args.output, args.robot)
    check_report_output(args)
    robot = load_robot_arg(args)
    max_iter = option_integer(args.max_iter, "--max-iter", lo=1, hi=MAX_ITERATIONS)
    formulation, scale_from_data = campaign_formulation(args, ParameterLayout.for_robot(robot, base=args.base,
                                                                                        tool=args.tool))
    solver = args.solver if args.solver not in (None, "auto") else (
        "levenberg-marquardt" if formulation.kind != "bounded" else default_solver("bounded", formulation.is_robust))
    check_solver(solver, formulation)
    validation = read_validation_campaign(args, robot)
    campaign = load_campaign(args.data, robot) if read is None else read(args, robot)  # read once (up to 6 fits)
    scale = components = None
    size = plausible_size(args, robot)
    started = time.perf_counter()
    if scale_from_data:
        problem, scale = _problem_with_scale(args, robot, formulation, campaign, solver, max_iter)
        result = fit_campaign(problem, solver, {"max_iter": max_iter})
    elif read is not None and rotation_rows(args.measure):  # --sessions: the rotation weight of one file
        problem, result, components = fit_sessions(lambda c: campaign_problem(args, robot, formulation, c), campaign,
                                                   noise_from_args(args, robot), robot.characteristic_length(),
                                                   solver, {"max_iter": max_iter})
    else:
        problem = campaign_problem(args, robot, formulation, campaign)
        result = fit_campaign(problem, solver, {"max_iter": max_iter})
    time_s = time.perf_counter() - started
    noise = campaign_trust.noise_doubt(problem, result)
    notes = campaign_trust.campaign_warnings(problem, result, size, noise) + [n for n in (_lambda_note(problem),) if n]
    for note in notes:
        warnings.warn(note, OptcalWarning, stacklevel=1)
    untrusted = trust.verdict(problem, result, [noise], campaign_trust.start_error(problem))
    keep_best = bool(getattr(args, "keep_best", False))
    wrote = untrusted is None or keep_best
    calibrated = result.calibrated_robot()
    if wrote:
        write_calibrated(calibrated, args.output, args.robot,
                         header=f"calibrated by optcal identify from {source_text(problem, args)}: solver {solver}, "
                                f"formulation {formulation.describe()}, status {result.status.value}"
                                f"{header_note(problem)}", **urdf_options(args))
    if args.residuals:
        write_residuals(args.residuals, problem, result.x)
    out = {"robot": robot.name, "data": str(args.data), "output": str(args.output) if wrote else None,
           "written": wrote, "trusted": untrusted is None, "untrusted_reason": untrusted,
           "n_rows": problem.n_data, "converged": result.converged, **result.to_json(),
           "residual": campaign_trust.residual_summary(problem, result), "time_s": time_s, "warnings": notes,
           "analysis": _analysis(problem),
           "residuals_file": args.residuals, "down_weighted_rows": down_weighted_rows(problem, result.x)}
    if components is not None:
        out["noise"] = components.to_dict(robot)
    if scale is not None:
        out["loss_scale"] = {"value": scale, "source": "data", "unit": "whitened (residual rows over their sigma)"}
    if validation is not None:
        out["validation"] = validate_on_campaign(robot, calibrated, validation, max_iter)
    if has_sessions(problem):
        out.update(session_json(problem, result))
    if getattr(args, "report", None) is not None:
        out["report"] = write_campaign_report(args.report, problem, result, source_text(problem, args),
                                              report_inputs(args), out.get("validation"))
    if args.json:
        print_json(out)
    else:
        _print_identify(out, problem, result, robot, args, solver)
    if untrusted is not None:
        print(trust.refusal(untrusted, (args.output,), keep_best), file=sys.stderr)
        return trust.EXIT_UNTRUSTED
    return 0


def _lambda_note(problem) -> str | None:
    """The warning of a gcv / lcurve lambda at an end of its grid, or None."""
    choice = problem.lambda_choice  # None unless gcv / lcurve chose lambda
    return edge_warning(choice.method, choice.lam, choice.edge) if choice is not None and choice.edge else None


def _print_identify(out, problem, result, robot, args, solver) -> None:
    print(f"{robot.name}: {describe_data(problem, args)}, {len(problem.campaign.blocks)} blocks, "
          f"{problem.n_data} rows, {problem.n_x} unknowns, formulation {problem.formulation.describe()}, "
          f"solver {solver}")
    print(f"status: {result.status.value} ({result.message}), {result.iterations} iterations")
    if out.get("noise", {}).get("rounds", 1) > 1:
        n = out["noise"]
        print(f"  re-weighted fits: {n['rounds']} (rotation weight {n['rotation_scale']:.4g} {robot.length_unit}/rad "
              f"from the residuals), {n['iterations']} iterations in all; the status is the last fit's")
    rows = [[n, v, problem.layout.unit_of(n)] for n, v in result.parameters.items()]
    print(format_table(["parameter", "error", "unit"], rows))
    print(format_table(["nuisance", "estimate"], [[n, v] for n, v in result.nuisance.items()]))
    print(format_table(["block", "type", "rows", "rms", "max"],
                       [[b["block"], b["type"], b["rows"], b["rms"], b["max"]] for b in result.blocks]))
    if "sessions" in out:
        print(session_table(out["sessions"], robot))
    print("gauges: " + ("; ".join(result.gauges) or "none"))
    print("redundant robot parameters: " + ("; ".join(result.robot_redundancies) or "none"))
    if "validation" in out:
        v = out["validation"]
        print(f"validation on {v['campaign']} (its nuisance fitted, the robot held):")
        print(format_table(["block", "type", "rows", "nominal rms", "calibrated rms"],
                           [[a["block"], a["type"], a["rows"], a["rms"], c["rms"]]
                            for a, c in zip(v["nominal"]["blocks"], v["calibrated"]["blocks"])]))
    if out["residuals_file"]:
        print(f"wrote residuals to {out['residuals_file']}")
    if out["output"]:
        print(f"wrote {args.output}")
    if "report" in out:
        print(f"wrote {out['report']['report']} and {len(out['report']['figures'])} figures")


def check_solver(solver: str, formulation) -> None:
    """One line for a solver that does not exist or cannot run ``formulation`` (before any work)."""
    try:
        cls = solver_class(solver)
    except SolverError as exc:
        raise ProblemError(f"{option('--solver')}: {exc}") from None
    if formulation.kind not in cls.supports or (formulation.is_robust and not cls.robust):
        what = f"the {formulation.kind} formulation" if formulation.kind not in cls.supports else \
            f"the robust loss {formulation.loss}"
        raise ProblemError(f"{option('--solver')}: solver '{solver}' does not support {what} "
                           f"(supported formulations: {', '.join(sorted(cls.supports))})")


def read_validation_campaign(args, robot):
    """``--validate``: a campaign file, or a CSV as a campaign of one ``--measure`` block; None without."""
    if args.validate is None:
        return None
    if data_is_campaign(args.validate):  # a .yaml/.yml that is no campaign: one line, as for the data
        return load_campaign(args.validate, robot)
    ms = read_measurements_csv(args.validate, robot)
    return Campaign(str(args.validate), [block_from_measurements(measure_type(args.measure), 0, args.validate, ms,
                                                                 None, noise_from_args(args, robot), robot)],
                    {}, kind="measurement file")


def run_analyze(args) -> int:
    robot = load_robot_arg(args)
    problem = campaign_problem(args, robot)
    out = {"robot": robot.name, "campaign": str(args.data), "n_rows": problem.n_data, **_analysis(problem)}
    if args.json:
        print_json(out)
        return 0
    print(f"{robot.name}: campaign {args.data}, {len(problem.campaign.blocks)} blocks, {problem.n_data} rows")
    print(f"rank {out['rank']} of {problem.n_full} unknowns ({len(problem.nuisance_names)} nuisance)")
    print("gauges (what the campaign cannot see):")
    for w in out["gauges"] or ["none"]:
        print(f"  - {w}")
    print("redundant robot parameters:")
    for w in out["robot_redundancies"] or ["none"]:
        print(f"  - {w}")
    print("held at the start: " + (", ".join(out["redundant"]) or "none"))
    return 0
