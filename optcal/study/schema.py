"""Problem (study) files: schema and validation into the resolved :class:`~optcal.study.spec.StudySpec`.

A problem file is YAML read with a safe loader only (no Python objects, no expressions;
duplicated keys are errors): a problem file cannot execute code. Every value is checked here,
once, and every message is one line naming the file and the dotted field, e.g.
``problem file 'p.yaml', field 'noise.joint.half_width': expected a number >= 0, got -1``.
The schema itself is documented in README.md, section "Studies: problem files".

The resolved spec holds the robot (a frozen :class:`~optcal.model.Robot`), pose files already
read, and every number converted to optcal's internal units (lengths in the robot's length unit,
angles in radians), so a worker on another machine needs nothing but the spec.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..checks import Checks, show, text
from ..errors import DataError, ModelError, ProblemError
from ..io_yaml import safe_load_yaml
from ..limits import MAX_LIST, MAX_SEED, MAX_TRIALS
from ..measurement_types.registry import measure_type
from ..analysis.numeric import estimated_unknowns
from ..model import ParameterLayout, load_robot
from ..problem.backends import BACKENDS, resolve_backend
from .schema_grid import parse_grid, parse_sweep
from .schema_noise import parse_noise, parse_true_errors
from .schema_poses import parse_measured, parse_poses
from .spec import PoseSource, StudySpec

KIND = "problem file"
MEASURES = ("position", "pose")
ANALYSES = ("study", "trial")

TOP_KEYS = ("name", "description", "kind", "robot", "chain", "measure", "base", "tool", "params", "fix",
            "true_errors", "calibration", "validation", "noise", "grid", "iterations", "tolerance", "trials",
            "seed", "backend", "sweep", "report", "analysis", "reference", "keep")


class ProblemChecks(Checks):
    """The checkers of a problem file (:class:`optcal.checks.Checks`; named files are relative to it)."""

    def __init__(self, path):
        super().__init__(KIND, path, ProblemError)


# ---- entry points ----------------------------------------------------------------------------

def load_problem(path, document=None) -> StudySpec:
    """Read and validate a simulation problem file.

    Parameters
    ----------
    path : str or Path
    document : dict, optional
        The already parsed document (default: read ``path`` with the safe loader).

    Returns
    -------
    StudySpec

    Raises
    ------
    ProblemError
        One line naming the file and the dotted field.
    ModelError
        From the robot file the problem names.
    """
    doc = safe_load_yaml(path, KIND) if document is None else document
    return parse_problem(doc, path)


def _keep(ctx, value, layout):
    """``keep: [NAME, ...]`` -> tuple of names of the layout (None when absent)."""
    if value is None:
        return None
    for k, name in enumerate(ctx.items(value, "keep", maximum=MAX_LIST, what="parameter names")):
        ctx.names([name], f"keep[{k}]", layout.names)
    return tuple(value)


def _check_pose_counts(ctx, layout, measure, count, cases, measured, grid) -> None:
    """Every calibration set must give at least as many equations as the unknowns each grid
    formulation estimates from the data (as identify: :func:`optcal.analysis.numeric.estimated_unknowns`,
    the identifiable combinations, or the free frame parameters of regularized and bounded)."""
    rows = measure_type(measure).rows({})
    field_counts = [("calibration.count", count)] if not measured else []
    field_counts += [("sweep.calibration_poses", c.calibration_poses) for c in cases if c.calibration_poses]
    short = [(fieldname, k) for fieldname, k in field_counts if k * rows < layout.n]
    if not short:  # equations for every parameter: no analysis needed
        return
    needs = {e.formulation: estimated_unknowns(layout, measure, e.formulation) for e in grid}
    kind = max(needs, key=lambda f: needs[f][0])
    n, what = needs[kind]
    for fieldname, k in short:
        if k * rows < n:
            ctx.fail(fieldname, f"{k} poses x {rows} {measure} rows = {k * rows} equations < {n} {what} of "
                                f"the {kind} formulation (use at least {-(-n // rows)} poses)")


def parse_problem(doc, path="<problem>", *, check_pose_counts: bool = True) -> StudySpec:
    """Validate a parsed problem document (see :func:`load_problem`).

    ``check_pose_counts=False`` leaves the "enough equations for what each formulation
    estimates" check to the caller (a pose-selection study checks its own pose counts).
    """
    ctx = ProblemChecks(path)
    if not isinstance(doc, dict):
        ctx.fail(None, f"expected a mapping at the top level, got {type(doc).__name__}")
    ctx.mapping(doc, None, TOP_KEYS, required=("robot", "grid"))
    kind = doc.get("kind", "simulation")
    if kind != "simulation":
        ctx.fail("kind", f"expected simulation here (real_data files are run by optcal.study.realdata), "
                         f"got {show(kind)}")
    name = ctx.string(doc.get("name", Path(str(path)).stem), "name")
    description = doc.get("description", "")
    if description != "":
        description = ctx.string(description, "description", single_line=False)
    robot_path = ctx.file(doc["robot"], "robot")
    chain = ctx.string(doc["chain"], "chain") if doc.get("chain") is not None else None  # URDF robots
    try:
        robot = load_robot(robot_path, chain)
    except (ModelError, DataError) as exc:
        raise ProblemError(f"{ctx.loc('robot')}: {str(exc).splitlines()[0]}") from None
    measure = ctx.choice(doc.get("measure", "position"), "measure", MEASURES)
    base = ctx.boolean(doc.get("base", False), "base")
    tool = ctx.boolean(doc.get("tool", False), "tool")
    layout = ParameterLayout.for_robot(robot, base=base, tool=tool)
    params, fix = _selection(ctx, doc, layout)

    cal = doc.get("calibration")
    measured = None
    if isinstance(cal, dict) and "measurements" in cal:
        extra = [k for k in cal if k != "measurements"]
        if extra:
            ctx.fail(f"calibration.{extra[0]}", "measured data replaces simulated poses; remove this key")
        measured = parse_measured(ctx, cal["measurements"], robot, measure)
        for key in ("true_errors", "noise"):
            if doc.get(key) is not None:
                ctx.fail(key, "not used with measured data (calibration.measurements); remove it")
        if doc.get("validation") is not None:
            ctx.fail("validation", "with measured data the validation poses are the held-out "
                                   "measurements (calibration.measurements.holdout)")
        calibration = PoseSource(count=len(measured.q))
        validation = PoseSource(count=max(1, int(round(measured.holdout * len(measured.q)))))
        true_errors = None
    else:
        calibration = parse_poses(ctx, cal, "calibration", robot, 60)
        validation = parse_poses(ctx, doc.get("validation"), "validation", robot, 60)
        true_errors = parse_true_errors(ctx, doc.get("true_errors"), layout)
    noise = parse_noise(ctx, doc.get("noise"), robot, measure)
    grid = parse_grid(ctx, doc["grid"], layout)
    iterations = ctx.integer(doc.get("iterations", 20), "iterations", lo=1, hi=10_000)
    tolerance = (ctx.number(doc["tolerance"], "tolerance", lo=0.0, lo_open=True)
                 if doc.get("tolerance") is not None else None)
    trials = ctx.integer(doc.get("trials", 1), "trials", lo=1, hi=MAX_TRIALS)
    seed = ctx.integer(doc.get("seed", 0), "seed", lo=0, hi=MAX_SEED)
    backend = resolve_backend(ctx.choice(doc.get("backend", "auto"), "backend", BACKENDS), robot)  # once, here
    sweep_key, cases = parse_sweep(ctx, doc.get("sweep"))
    if sweep_key == "calibration_poses" and measured is not None:
        ctx.fail("sweep.calibration_poses", "not available with measured data")
    report = ctx.mapping(doc.get("report", {}) or {}, "report", ("figures", "history_trials"))
    figures = ctx.boolean(report.get("figures", True), "report.figures")
    history_trials = ctx.integer(report.get("history_trials", 20), "report.history_trials", lo=0, hi=MAX_TRIALS)
    analysis = ctx.choice(doc.get("analysis", "study"), "analysis", ANALYSES)
    ref = ctx.mapping(doc.get("reference") or {}, "reference", None, what="a mapping of name: number")
    reference = tuple((ctx.string(k, f"reference.{text(k)}"), ctx.number(v, f"reference.{text(k)}"))
                      for k, v in ref.items())
    cal_layout = layout if params == "all" and fix is None else layout.select(params, fix)
    keep = _keep(ctx, doc.get("keep"), cal_layout)
    if check_pose_counts:
        _check_pose_counts(ctx, cal_layout, measure, calibration.count, cases, measured is not None, grid)
    return StudySpec(
        path=str(path), name=name, description=description.strip(), robot=robot, measure=measure,
        base=base, tool=tool, true_errors=true_errors, calibration=calibration, validation=validation,
        noise=noise, grid=grid, iterations=iterations, tolerance=tolerance, trials=trials, seed=seed,
        backend=backend, cases=cases, sweep_key=sweep_key, measured=measured, figures=figures,
        analysis=analysis, history_trials=history_trials, reference=reference, keep=keep,
        document=json.dumps(doc, sort_keys=True, default=str),
        params=params, fix=fix)


def _selection(ctx, doc, layout):
    """``params`` / ``fix`` of a problem file as comma-joined strings, checked on ``layout``."""
    out = []
    for key, default in (("params", "all"), ("fix", None)):
        value = doc.get(key, default)
        if isinstance(value, list) and value and all(isinstance(v, str) for v in value):
            value = ",".join(value)
        if value is not None:
            ctx.string(value, key, what="a name list (all, offsets, frames or NAME,...)")
        out.append(value)
    try:
        layout.select(out[0], out[1], params_field=ctx.loc("params"), fix_field=ctx.loc("fix"))
    except ModelError as exc:
        raise ProblemError(str(exc)) from None
    return out[0], out[1]
