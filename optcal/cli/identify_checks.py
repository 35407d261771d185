"""What ``optcal identify`` (and ``analyze``) check and report beyond the fit (issue 11 items 4-7).

* choice of what to calibrate: ``--params all|offsets|frames|NAME,...`` and ``--fix NAME,...``
  (:meth:`optcal.model.ParameterLayout.select`), shared with ``analyze``;
* the default solver of each formulation (:func:`choose_solver`);
* stated noise ``--sigma-position``, ``--sigma-rotation`` (:class:`~optcal.problem.noise.NoiseModel`)
  or the variance-component estimate (:mod:`optcal.problem.variance_components`);
* plausibility limits ``--plausible-length``, ``--plausible-angle``
  (:mod:`optcal.problem.plausibility`);
* ``--validate OTHER.csv`` (held-out error), ``--residuals OUT.csv`` (per-pose residuals), the
  rows a robust loss down-weighted, orientation columns ignored by ``--measure position``.
"""
from __future__ import annotations

import numpy as np

from ..analysis import numeric
from ..checks import option, option_number
from ..data import read_measurements_csv
from ..errors import DataError, ProblemError, where
from ..io_atomic import check_output, probe_writable, same_file, write_text_atomic
from ..measurement_types.registry import rotation_rows
from ..problem.noise import OUTLIER_FACTOR, NoiseModel, outlier_poses, per_pose_errors
from ..problem.plausibility import PlausibleSize, plausibility_warnings, redundancy_warning
from ..solvers.policy import default_solver
from ..report.units import shown, stats_text



def positive_option(text, name) -> float | None:
    """``None`` or the positive finite number ``text`` of option ``name`` (ProblemError otherwise,
    :func:`optcal.checks.option_number`)."""
    return None if text is None else option_number(text, name, lo=0.0, lo_open=True)


def selected_layout(layout, args):
    """``layout`` narrowed by ``--params`` / ``--fix`` (ModelError with the option's name)."""
    return layout.select(args.params, args.fix)


def check_outputs(args) -> None:
    """Refuse a ``--residuals`` path that is a folder, one of the inputs or another output, and
    probe its folder (before any work; ``-o`` and ``--ur-kinematics`` are checked by
    :func:`optcal.io_atomic.check_command_output`)."""
    if args.residuals is None:
        return
    check_output(args.residuals)
    for name, path in (("robot", args.robot), ("data", args.data), ("--mapping", args.mapping),
                       ("--validate", args.validate), ("-o", args.output),
                       ("--ur-kinematics", args.ur_kinematics)):
        if path is not None and same_file(path, args.residuals):  # one resolved path, or hard links
            raise ProblemError(f"{option('--residuals')}: '{args.residuals}' is also the {name} file; "
                               f"give the residuals a file of their own")
    probe_writable(args.residuals)


estimated_unknowns = numeric.estimated_unknowns
"""The unknowns a formulation estimates (:func:`optcal.analysis.numeric.estimated_unknowns`, shared
with the study files' check)."""


def with_limit_margin(robot, text):
    """``robot`` with every joint range widened by ``--limit-margin`` (robot angle / length unit),
    for reading data a hair outside the file's limits (TIAGo row 3: torso 0.350184 m, limit 0.35)."""
    if text is None:
        return robot
    return robot.with_limit_margin(option_number(text, "--limit-margin", lo=0.0))


def noise_from_args(args, robot) -> NoiseModel:
    """The stated noise (internal units: length, radians)."""
    sp = positive_option(args.sigma_position, "--sigma-position")
    sr = positive_option(args.sigma_rotation, "--sigma-rotation")
    if sr is not None and not rotation_rows(args.measure):
        raise ProblemError(f"{option('--sigma-rotation')}: only meaningful with --measure pose")
    return NoiseModel(sp, None if sr is None else sr / robot.angle_factor)


def plausible_size(args, robot) -> PlausibleSize:
    return PlausibleSize.for_robot(robot, positive_option(args.plausible_length, "--plausible-length"),
                                   positive_option(args.plausible_angle, "--plausible-angle"))


def choose_solver(requested, kind: str, robust: bool):
    """``(name, note)``: the requested solver, or the default of the formulation ``kind``
    (:func:`optcal.solvers.policy.default_solver`); ``note`` says so."""
    if requested is not None:
        return requested, None
    return default_solver(kind, robust), f"default solver for the {kind} formulation"


def read_validation(args, robot, mapping):
    """The ``--validate`` measurement set (orientation needed for pose data), or None."""
    if args.validate is None:
        return None
    val = read_measurements_csv(args.validate, robot, mapping)
    if rotation_rows(args.measure) and val.rotations is None:
        raise DataError(f"{where('measurement file', args.validate, column='rx')}: missing orientation columns "
                        f"(--validate with --measure pose needs rx, ry, rz or qw, qx, qy, qz)")
    return val


def orientation_ignored(problem) -> str | None:
    """Warning when the data hold orientations that ``--measure position`` does not fit."""
    ms = problem.measurements
    if not rotation_rows(problem.measure) and ms.rotations is not None:
        return (f"measurement file '{ms.source}': orientation columns are present but ignored with "
                f"--measure position (add --measure pose to fit them)")
    return None


def down_weighted_rows(problem, result) -> list[int]:
    """Data rows (1-based, as error messages number them) a robust loss counts less than the rest.

    A pose is down-weighted when its whitened residual norm exceeds the loss scale (Huber weight
    below 1, Cauchy weight below 1/2).
    """
    f = problem.formulation
    if not f.is_robust:
        return []
    norms = problem.pose_norms(problem.data_residual(result.x))
    return [int(i) + 1 for i in np.flatnonzero(norms > f.loss_scale)]


def write_residuals(path, problem, result) -> None:
    """Per-pose residuals of the calibration data as CSV, atomically.

    Columns: ``row`` (data row, 1-based), ``ex, ey, ez`` (model minus measured position, robot
    length unit), ``position_error`` (their norm); pose data add ``rotation_error`` (angle between
    model and measured orientation, robot angle unit); robust losses add ``robust_weight``.
    """
    robot = problem.layout.robot
    raw = problem.raw_residual(result.x)
    pos, rot = per_pose_errors(problem, result.x)
    cols = ["row", "ex", "ey", "ez", "position_error"]
    table = [np.arange(1, problem.n_poses + 1), raw[:, 0], raw[:, 1], raw[:, 2], pos]
    if rot is not None:
        cols.append("rotation_error")
        table.append(rot * robot.angle_factor)
    if problem.formulation.is_robust:
        cols.append("robust_weight")
        table.append(problem.robust_weights(result.x))
    lines = [",".join(cols)]
    for k in range(problem.n_poses):
        lines.append(",".join([str(k + 1)] + [repr(float(c[k])) for c in table[1:]]))
    write_text_atomic(path, "\n".join(lines) + "\n")


def check_warnings(problem, result, size: PlausibleSize) -> list[str]:
    """Warnings about the result: local minimum, implausible errors, parameters at bounds, rows."""
    notes = []
    if result.status.value == "local_minimum":
        notes.append(f"status local_minimum: {result.reason.split('; ')[-1]}")
    redundancy = redundancy_warning(problem.n_poses * problem.rows_per_pose, problem.analysis.rank, problem.kind)
    notes += ([redundancy] if redundancy else []) + plausibility_warnings(problem, result, size)
    if not problem.formulation.is_robust:
        note = outlier_warning(problem, result)
        if note:
            notes.append(note)
    rows = down_weighted_rows(problem, result)
    if rows:
        notes.append(f"{problem.formulation.loss} loss down-weighted {len(rows)} of {problem.n_poses} "
                     f"rows: {', '.join(map(str, rows[:50]))}{' ...' if len(rows) > 50 else ''}")
    return notes


def outlier_warning(problem, result) -> str | None:
    """The poses a least-squares fit leaves far above the others (:func:`optcal.problem.noise.outlier_poses`)."""
    pos, _ = per_pose_errors(problem, result.x)
    idx, med = outlier_poses(problem, pos)
    if not idx.size:
        return None
    unit = problem.layout.robot.length_unit
    rows = ", ".join(str(i + 1) for i in idx[:20]) + (" ..." if idx.size > 20 else "")
    return (f"{idx.size} of {problem.n_poses} poses have position errors above {OUTLIER_FACTOR:g} x the median "
            f"{med:.4g} {unit} (rows {rows}: up to {float(pos[idx].max()):.4g} {unit}): outliers pull a "
            f"least-squares fit; check those measurements or use --loss huber --loss-scale S")


def print_extras(out: dict, robot, result) -> None:
    """Human lines of the noise, validation and robust-loss parts of the identify JSON ``out``."""
    noise = out["noise"]
    if noise["sigma_position"] is not None:
        how = noise["source"] if noise["converged"] else f"{noise['source']}, not converged in {noise['rounds']} fits"
        line = f"noise ({how}): sigma position {shown(noise['sigma_position'], robot.length_unit)}"
        if noise["sigma_rotation"] is not None:
            line += (f", sigma rotation {shown(noise['sigma_rotation'], robot.angle_unit)} (rotation rows "
                     f"weighted {noise['rotation_scale']:.4g} {robot.length_unit}/rad)")
        print(line)
    val = result.validation
    if val is not None:
        line = (f"validation ({val.n} held-out poses) position error (%s): %s" % stats_text(
            {"rms": val.rms, "mean": val.mean, "max": val.max}, robot.length_unit))
        if val.rotation_rms is not None:
            line += "; rotation (%s): %s" % stats_text(
                {"rms": val.rotation_rms, "mean": val.rotation_mean, "max": val.rotation_max}, robot.angle_unit)
        print(line)
    unit = robot.length_unit
    if "lambda_cv" in out:
        c = out["lambda_cv"]
        print(f"lambda {c['lambda']:g} by {c['folds']}-fold cross-validation on the data ({c['rule']})")
    if "lambda_evidence" in out:
        c = out["lambda_evidence"]
        test = (f"likelihood ratio statistic {c['rlrt']:.3g} of the best lambda against frames only, 5 % critical "
                f"value {c['critical']:.3g}")
        if c["frames_only"]:
            print(f"frames only (joint errors at 0): {test}")
        else:
            print(f"lambda {c['lam']:.4g} by maximum marginal likelihood ({test})")
    if "prior" in out:
        p = out["prior"]
        print(f"prior: length {p['length']:g} {unit}, angle {p['angle'] * robot.angle_factor:g} {robot.angle_unit}; "
              f"lambda {p['lambda']:.4g} ({p['lambda_source']})")
    if "loss_scale" in out:
        print(f"loss scale {out['loss_scale']['value']:.4g} {unit} from the data")
    cv = out.get("cross_validation")
    if cv is not None:
        line = (f"cross-validation ({cv['method']}, {cv['folds']} folds) held-out position error ({unit}): rms "
                f"{cv['position']['rms']:.6g} +- {cv['position']['rms_se']:.2g}, mean {cv['position']['mean']:.6g}, "
                f"max {cv['position']['max']:.6g}")
        if cv["rotation"] is not None:
            line += f"; rotation ({robot.angle_unit}): rms {cv['rotation']['rms']:.6g}"
        print(line)
    if out["down_weighted_rows"]:
        print(f"down-weighted rows: {', '.join(map(str, out['down_weighted_rows']))}")
    if out["residuals_file"]:
        print(f"wrote {out['residuals_file']}")
