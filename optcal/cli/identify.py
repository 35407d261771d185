"""``optcal identify ROBOT.yaml DATA.csv -o CALIBRATED.yaml [...]``: identify the kinematic errors.

Reads the robot and the measurements (docs/spec.md section 3 CSV, or another layout through
``--mapping MAPPING.yaml``), builds a :class:`~optcal.problem.CalibrationProblem` for the
chosen formulation, solves it with the chosen back end, writes the calibrated robot file
(docs/spec.md section 1; base/tool written when calibrated) and prints the docs/spec.md section 4 JSON
(``--json``) or a table. A calibration that is not trustworthy (status not converged, or a start
far off: :mod:`optcal.cli.identify_trust`) exits 3 and writes the (finite) best iterate only with
``--keep-best``; bad input exits with status 2 and writes nothing. A calibrated
base or tool frame starts at its closed-form estimate (:mod:`optcal.problem.frame_start`, JSON
``start``): measured on the UR10e camera data it gives the same pose fit as the former
position-only warm start (3.026 mm, 0.378 deg RMS) without the extra fit.
What to calibrate (``--params``, ``--fix``), the default solver, noise weighting, plausibility,
``--validate`` and ``--residuals`` live in :mod:`optcal.cli.identify_checks`; the fit itself (loss
scale, lambda, prior, bounds, ``--cv``) in :mod:`optcal.cli.identify_fit`.
"""
from __future__ import annotations

import sys
import warnings
from typing import TYPE_CHECKING

from ..analysis.joint_terms import without_weak_terms
from ..analysis.numeric import check_keep
from ..data import load_mapping, read_measurements_csv
from ..data.measurements import check_pose_count
from ..checks import option, option_integer
from ..errors import OptcalWarning, ProblemError
from ..io_atomic import write_bytes_atomic, write_text_atomic
from ..limits import MAX_ITERATIONS
from ..lazy import lazy_module
from ..measures.campaign_path import data_is_campaign
from ..model import ParameterLayout
from ..problem.diagnostics import diagnose, solution_warning
from ..report.units import shown, stats_text, units_by_kind
from . import identify_checks as checks
from . import identify_trust as trust
from .identify_fit import cross_validation, cv_splits, fit, settings_from_args
from . import identify_report as report
from .common import format_table, load_robot_arg, print_json
from .robot_output import (check_calibrated_output, render_calibrated, ur_kinematics_text, ur_segments, urdf_options,
                           warn_notes)

if TYPE_CHECKING:
    from . import campaign, sessions
else:  # loaded for a campaign file or --sessions only
    campaign, sessions = lazy_module("optcal.cli.campaign"), lazy_module("optcal.cli.sessions")


def keep_from_args(args):
    """``--keep NAME,...`` as a tuple of names (None when not given); ProblemError when empty."""
    if getattr(args, "keep", None) is None:
        return None
    names = tuple(n.strip() for n in args.keep.split(","))
    if not all(names):
        raise ProblemError(f"{option('--keep')}: expected NAME,... (comma-separated parameter names), got {args.keep!r}")
    return names


def identify(args):
    """Run the identification of the parsed options; returns ``(result, problem, robot, extras)``
    with ``extras`` the checks' inputs and outputs (:mod:`optcal.cli.identify_checks`): plausible
    sizes, the default-solver note, the noise (:class:`VarianceComponents`), the fit settings
    (:mod:`optcal.cli.identify_fit`) and the measurements."""
    checks.check_outputs(args)
    report.check_report_output(args)
    robot = load_robot_arg(args)
    if args.ur_kinematics is not None:
        ur_segments(robot, args.robot)  # a robot that is not a UR fails before the solve
    mapping = load_mapping(args.mapping) if args.mapping else None
    reading = checks.with_limit_margin(robot, args.limit_margin)  # the data only; the file keeps its limits
    ms = read_measurements_csv(args.data, reading, mapping)
    validation = checks.read_validation(args, reading, mapping)
    layout = checks.selected_layout(ParameterLayout.for_robot(robot, base=args.base, tool=args.tool), args)
    layout, term_notes = without_weak_terms(layout, ms.q)  # compliance / scale the poses cannot determine
    keep = keep_from_args(args)
    if keep is not None:
        check_keep(layout, keep)
    max_iter = option_integer(args.max_iter, "--max-iter", lo=1, hi=MAX_ITERATIONS)
    check_pose_count(ms, layout, args.measure, *checks.estimated_unknowns(layout, args.measure, args.formulation))
    noise = checks.noise_from_args(args, robot)
    extras = {"plausible": checks.plausible_size(args, robot), "notes": [], "json": {}, "ms": ms,
              "validation": validation, "term_notes": term_notes}
    solver_name, extras["solver_note"] = checks.choose_solver(args.solver, args.formulation, args.loss != "linear")
    # from problem.x0: the closed-form frames; the defaults of optcal.solvers.policy (as the Python
    # API's calibrate): stated noise, or the rotation weight from variance-component estimation
    extras["settings"] = settings = settings_from_args(
        args, layout, noise, solver_name, {"max_iter": max_iter, "validation": validation}, keep)
    if args.cv is not None:
        cv_splits(args.cv, ms.n_poses)  # a bad --cv fails before the solve
    result, problem, extras["noise"] = fit(settings, ms, extras)
    return result, problem, robot, extras


def parameter_rows(result, robot, held=frozenset()) -> list:
    """Rows ``[name, error, unit, std]`` of identify's table in display units
    (:mod:`optcal.report.units`: one length unit, mm or um, and one angle unit, deg or mdeg,
    for the whole table; the files and the JSON keep the robot's units). Parameters in ``held``
    (redundant ones a formulation holds at 0) say so in the std column."""
    names = list(result.parameters)
    units = [result.layout.unit_of(n) for n in names]
    by_unit = units_by_kind([result.parameters[n] for n in names], units, robot.length_unit, robot.angle_unit)
    rows = []
    for name, unit in zip(names, units):
        d = by_unit[unit]
        std = "held (redundant)" if name in held else d.text(result.std.get(name, float("nan")), 2)
        rows.append([name, d.text(result.parameters[name], sign=True), d.name, std])
    return rows


def _ur_segments(calibrated, args):
    """The UR description's segments of ``calibrated`` (``--ur-kinematics``), or None."""
    if args.ur_kinematics is None:
        return None
    return ur_segments(calibrated, args.robot)


def _write_outputs(args, calibrated, result, problem, segments) -> dict | None:
    """Write ``-o`` (and ``--ur-kinematics``): both files are computed and checked first, so a
    failure leaves neither behind; returns the URDF export report (None for YAML output)."""
    header = (f"calibrated by optcal identify from {args.data}: solver {result.solver}, "
              f"formulation {problem.formulation.describe()}, status {result.status.value}")
    data, urdf = render_calibrated(calibrated, args.output, args.robot, header, **urdf_options(args))
    ur_text = None if segments is None else ur_kinematics_text(
        calibrated, args.ur_kinematics, segments, args.ur_hash, f"calibrated by optcal identify from {args.data}")
    write_bytes_atomic(args.output, data)
    warn_notes(urdf)
    if ur_text is not None:
        write_text_atomic(args.ur_kinematics, ur_text)
    return urdf


def run(args) -> int:
    if args.sessions or args.more_data:  # one robot, one frame per file (optcal.cli.sessions)
        return sessions.run(args)
    if getattr(args, "joint_side", None) is not None:
        raise ProblemError(f"{option('--joint-side')}: needs --sessions (in a campaign file: 'joint_side:' on "
                           f"its blocks)")
    if data_is_campaign(args.data):  # a campaign of several measurement blocks (optcal.cli.campaign)
        return campaign.run_identify(args)
    check_calibrated_output(args.output, args.robot)
    result, problem, robot, extras = identify(args)
    diagnostics = diagnose(problem)
    at_solution = solution_warning(problem, result)
    diagnostics += [at_solution] if at_solution else []
    notes = checks.check_warnings(problem, result, extras["plausible"])
    ignored = checks.orientation_ignored(problem)
    notes = extras["term_notes"] + diagnostics + ([ignored] if ignored else []) + notes + extras["notes"]
    for note in notes:
        warnings.warn(note, OptcalWarning, stacklevel=1)
    if args.residuals:
        checks.write_residuals(args.residuals, problem, result)
    calibrated = result.calibrated_robot()
    segments = _ur_segments(calibrated, args)  # before anything is written (a non-UR robot fails here)
    untrusted = trust.verdict(problem, result)
    written = untrusted is None or args.keep_best
    urdf = _write_outputs(args, calibrated, result, problem, segments) if written else None
    out = {"robot": robot.name, "data": str(args.data), "output": str(args.output), "written": written,
           "trusted": untrusted is None, "untrusted_reason": untrusted,
           "n_poses": problem.n_poses, **result.to_json(), "backend": problem.backend_name,
           "start": problem.frame_start.to_json(robot),
           "lambda_method": problem.lam_method,
           "analysis": {"rank": problem.analysis.rank, "identifiable": list(problem.analysis.kept),
                        "redundant": list(problem.analysis.dropped)},
           "diagnostics": diagnostics, "warnings": notes, "solver_choice": extras["solver_note"],
           "noise": extras["noise"].to_dict(robot),
           "down_weighted_rows": checks.down_weighted_rows(problem, result),
           "residuals_file": args.residuals, **extras["json"]}
    if args.cv is not None:
        out["cross_validation"] = cross_validation(extras["settings"], extras["ms"], args.cv)
    prediction = report.validation_prediction(result, problem, extras["validation"])
    if prediction is not None:
        out["validation"] = report.validation_json(out["validation"], prediction)
    reported = report.write_report(args, problem, result, extras["validation"], prediction)
    if reported is not None:
        out["report"] = reported
    extras["prediction"], extras["reported"] = prediction, reported
    if urdf is not None:
        out["urdf"] = urdf
    if segments is not None:
        out["ur_kinematics"] = {"output": args.ur_kinematics, "kinematics": segments, "written": written}
    if args.json:
        print_json(out)
    else:
        print_table(out, problem, result, robot, extras)
        if written:
            print(f"wrote {args.output}" + (f" and {args.ur_kinematics}" if segments is not None else ""))
    if untrusted is not None:
        print(trust.refusal(untrusted, (args.output, args.ur_kinematics), args.keep_best), file=sys.stderr)
        return trust.EXIT_UNTRUSTED
    return 0


def print_table(out: dict, problem, result, robot, extras) -> None:
    """The human form of the identify document ``out`` (status, parameter table, residuals)."""
    res = result.residual
    note = f" ({extras['solver_note']})" if extras["solver_note"] else ""
    print(f"{robot.name}: {problem.n_poses} poses, {problem.measure}, formulation "
          f"{problem.formulation.describe()}, solver {result.solver}{note}, evaluation {problem.backend_name}")
    start = problem.frame_start
    if start.method != "nominal":
        print(f"start: base/tool frames in closed form ({start.method}), nominal robot at "
              f"{shown(start.position_rms, robot.length_unit)} RMS")
    print(f"status: {result.status.value} ({result.reason.split('; ')[0]}), {result.iterations} iterations, "
          f"{result.time_s * 1e3:.3g} ms")
    fits = extras["noise"]
    if fits.rounds > 1:
        print(f"  re-weighted fits: {fits.rounds} (rotation weight from the residuals), {fits.iterations} "
              f"iterations in all; the status is the last fit's")
    f = problem.formulation  # reduced, and constrained by default, hold the redundant parameters at 0
    held = set(problem.analysis.dropped) if f.kind in ("reduced", "constrained") and f.constraints is None else set()
    print(format_table(["parameter", "error", "unit", "std"], parameter_rows(result, robot, held)))
    if held:
        print(f"held: {len(held)} redundant parameter(s) stay at 0; the kept ones carry their combinations "
              f"(JSON 'combinations')")
    print("residual position error (%s): %s" % stats_text(
        {"rms": res.rms, "mean": res.mean, "max": res.max}, robot.length_unit))
    if res.rotation_rms is not None:
        print("residual rotation error (%s): %s" % stats_text(
            {"rms": res.rotation_rms, "mean": res.rotation_mean, "max": res.rotation_max}, robot.angle_unit))
    checks.print_extras(out, robot, result)
    report.print_uncertainty(result)
    if extras.get("prediction") is not None:
        report.print_prediction(extras["prediction"], robot)
    if extras.get("reported") is not None:
        print(f"wrote {extras['reported']['report']} and {len(extras['reported']['figures'])} figures")
