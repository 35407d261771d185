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
import math
from pathlib import Path

import numpy as np

from ..checks import Checks, join, show, text
from ..errors import DataError, ModelError, ProblemError
from ..model import ParameterLayout, load_robot
from ..model.layout import is_angle, split_name
from ..io_yaml import safe_load_yaml
from ..limits import MAX_CANDIDATES, MAX_LIST, MAX_POSES, MAX_SEED, MAX_TRIALS
from ..problem.backends import BACKENDS, resolve_backend
from ..problem.formulation import KINDS as FORMULATIONS
from ..problem.formulation import LAMBDA_METHODS as LAMBDA_WORDS
from ..problem.formulation import LOSSES
from .spec import (STREAMS, Case, Distribution, GridEntry, Measured, NoiseModel, PoseSource,  # noqa: F401 (API)
                   StudySpec, TrueErrors)

KIND = "problem file"
MEASURES = ("position", "pose")
SAMPLERS = ("uniform", "csv", "design")
DISTRIBUTIONS = ("uniform", "normal", "gaussian")  # gaussian = normal
SWEEPS = ("noise_scale", "calibration_poses")
ANALYSES = ("study", "trial")

TOP_KEYS = ("name", "description", "kind", "robot", "chain", "measure", "base", "tool", "params", "fix",
            "true_errors", "calibration", "validation", "noise", "grid", "iterations", "tolerance", "trials",
            "seed", "backend", "sweep", "report", "analysis", "reference", "keep")
GRID_KEYS = ("formulation", "solver", "label", "lambda", "bounds", "loss", "loss_scale", "rtol",
             "options")
LENGTH_UNITS = {"mm": 1.0, "m": 1000.0}          # value in mm per unit
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}  # value in rad per unit

# ---- small validators ------------------------------------------------------------------------

class ProblemChecks(Checks):
    """The checkers of a problem file (:class:`optcal.checks.Checks`) and its relative file paths."""

    def __init__(self, path):
        super().__init__(KIND, path, ProblemError)

    def file(self, value, fieldname):
        name = self.string(value, fieldname)
        p = Path(name)
        if not p.is_absolute():
            p = Path(self.path).parent / p
        if p.exists() and not p.is_file():
            self.fail(fieldname, f"{text(name)!r} is not a regular file (a folder, FIFO or device)")
        if not p.is_file():
            self.fail(fieldname, f"file not found: {text(name)!r} (paths are relative to the problem file)")
        return p


def _floats(a) -> tuple:
    return tuple(float(v) for v in np.ravel(a))


# ---- sections --------------------------------------------------------------------------------

def _axes(ctx, value, fieldname, dim, *, lo=None):
    """One number or a list of ``dim`` numbers -> tuple of ``dim`` floats."""
    if isinstance(value, (list, tuple)):
        if len(value) != dim:
            ctx.fail(fieldname, f"expected one number or a list of {dim}, got {len(value)} values")
        return tuple(ctx.number(v, f"{fieldname}[{k}]", lo=lo) for k, v in enumerate(value))
    return (ctx.number(value, fieldname, lo=lo),) * dim


def _distribution(ctx, data, fieldname, dim, factors, *, unit_key=True, default_unit=None, units=None):
    """Parse ``{distribution, half_width|low+high|sigma, mean, unit}`` into internal units.

    ``factors`` ``(dim,)`` converts values in the declared unit to internal units (filled from
    ``units[unit]`` when a unit is given).
    """
    allowed = ("distribution", "half_width", "low", "high", "sigma", "mean") + (("unit",) if unit_key else ())
    ctx.mapping(data, fieldname, allowed, required=("distribution",))
    kind = ctx.choice(data["distribution"], join(fieldname, "distribution"), DISTRIBUTIONS)
    kind = "normal" if kind == "gaussian" else kind
    f = np.asarray(factors, dtype=float)
    if unit_key:
        unit = data.get("unit", default_unit)
        if unit is None:
            ctx.fail(join(fieldname, "unit"), f"missing ({' or '.join(units)})")
        ctx.choice(unit, join(fieldname, "unit"), tuple(units))
        f = f * units[unit]
    if kind == "uniform":
        has_hw = "half_width" in data
        has_lh = "low" in data or "high" in data
        if "sigma" in data:
            ctx.fail(join(fieldname, "sigma"), "a uniform distribution takes half_width or low/high")
        if has_hw == has_lh:
            ctx.fail(fieldname, "a uniform distribution needs half_width, or low and high (not both)")
        if has_hw:
            hw = np.asarray(_axes(ctx, data["half_width"], join(fieldname, "half_width"), dim, lo=0.0))
            c = np.asarray(_axes(ctx, data.get("mean", 0.0), join(fieldname, "mean"), dim))
        else:
            for key in ("low", "high"):
                if key not in data:
                    ctx.fail(join(fieldname, key), "missing (uniform distributions take both low and high)")
            if "mean" in data:
                ctx.fail(join(fieldname, "mean"), "give low/high or half_width/mean, not both")
            low = np.asarray(_axes(ctx, data["low"], join(fieldname, "low"), dim))
            high = np.asarray(_axes(ctx, data["high"], join(fieldname, "high"), dim))
            if np.any(low > high):
                ctx.fail(join(fieldname, "low"), "low is above high")
            c, hw = 0.5 * (low + high), 0.5 * (high - low)
        return Distribution("uniform", _floats(c * f), _floats(hw * f))
    for key in ("half_width", "low", "high"):
        if key in data:
            ctx.fail(join(fieldname, key), "a normal distribution takes sigma (and mean)")
    if "sigma" not in data:
        ctx.fail(join(fieldname, "sigma"), "missing")
    s = np.asarray(_axes(ctx, data["sigma"], join(fieldname, "sigma"), dim, lo=0.0))
    c = np.asarray(_axes(ctx, data.get("mean", 0.0), join(fieldname, "mean"), dim))
    return Distribution("normal", _floats(c * f), _floats(s * f))


def _length_units(robot):
    """Unit name -> robot length units per unit."""
    per_mm = 1.0 / LENGTH_UNITS[robot.length_unit]
    return {u: v * per_mm for u, v in LENGTH_UNITS.items()}


def _noise(ctx, data, robot, measure) -> NoiseModel:
    if data is None:
        return NoiseModel()
    ctx.mapping(data, "noise", ("joint", "measurement", "rotation"))
    joint = position = rotation = None
    if data.get("joint") is not None:
        kinds = [j.type for j in robot.joints]
        if all(k == "revolute" for k in kinds):
            joint = _distribution(ctx, data["joint"], "noise.joint", robot.n_joints, np.ones(robot.n_joints),
                                  units=ANGLE_UNITS)
        else:
            # mixed robots: 'unit' is the revolute joints' unit, prismatic joints use the length unit
            lu = _length_units(robot)[robot.length_unit]
            jd = dict(data["joint"])
            unit = jd.get("unit", "rad")
            ctx.choice(unit, "noise.joint.unit", tuple(ANGLE_UNITS))
            jd["unit"] = "x"
            f = [ANGLE_UNITS[unit] if k == "revolute" else lu for k in kinds]
            joint = _distribution(ctx, jd, "noise.joint", robot.n_joints, f, units={"x": 1.0})
    if data.get("measurement") is not None:
        position = _distribution(ctx, data["measurement"], "noise.measurement", 3, np.ones(3),
                                 units=_length_units(robot))
    if data.get("rotation") is not None:
        if measure != "pose":
            ctx.fail("noise.rotation", "rotation noise needs 'measure: pose'")
        rotation = _distribution(ctx, data["rotation"], "noise.rotation", 3, np.ones(3), units=ANGLE_UNITS)
    return NoiseModel(joint, position, rotation)


def _kind_groups(name: str, robot=None) -> tuple[str, ...]:
    """Keys that may give a value for parameter ``name``: its kind, then 'angle'/'length'
    (``robot``: a joint-origin ``.offset`` is an angle only on a revolute joint)."""
    return (split_name(name)[0], "angle" if is_angle(name, robot) else "length")


def _true_errors(ctx, data, layout) -> TrueErrors:
    if data is None:
        return TrueErrors(values=(0.0,) * layout.n)
    ctx.mapping(data, "true_errors", ("values", "random"))
    if ("values" in data) == ("random" in data):
        ctx.fail("true_errors", "give either 'values' (a table by parameter name) or 'random' "
                                "(a distribution per parameter kind)")
    if "values" in data:
        table = ctx.mapping(data["values"], "true_errors.values", layout.names)
        vals = np.zeros(layout.n)
        for name, v in table.items():
            vals[layout.index(name)] = ctx.number(v, f"true_errors.values.{name}")
        return TrueErrors(values=tuple(float(v) for v in layout.from_file(vals)))
    kinds = sorted({split_name(n)[0] for n in layout.names}) + ["angle", "length"]
    table = ctx.mapping(data["random"], "true_errors.random", tuple(kinds))
    parsed = {k: _distribution(ctx, v, f"true_errors.random.{k}", 1, [1.0], unit_key=False)
              for k, v in table.items()}
    dists = []
    for name, f in zip(layout.names, layout.file_factors()):
        d = next((parsed[k] for k in _kind_groups(name, layout.robot) if k in parsed), None)
        dists.append(None if d is None else
                     Distribution(d.kind, _floats(np.asarray(d.center) / f), _floats(np.asarray(d.spread) / f)))
    return TrueErrors(random=tuple(dists))


def _read_pose_csv(path, robot) -> tuple:
    """Joint vectors ``(M, N)`` (internal units) of a pose file (:mod:`optcal.data.poses_csv`)."""
    from ..data.poses_csv import read_poses_csv

    try:
        Q = read_poses_csv(path, robot)
    except DataError as exc:
        raise ProblemError(str(exc).splitlines()[0]) from None
    return tuple(tuple(float(v) for v in q) for q in Q)


def _poses(ctx, data, fieldname, robot, default_count) -> PoseSource:
    if data is None:
        return PoseSource(count=default_count)
    ctx.mapping(data, fieldname, ("count", "sampler", "seed", "margin", "file", "index", "candidates", "vary"))
    sampler = ctx.choice(data.get("sampler", "uniform"), f"{fieldname}.sampler", SAMPLERS)
    seed = ctx.integer(data["seed"], f"{fieldname}.seed", lo=0, hi=MAX_SEED) if "seed" in data else None
    margin = ctx.number(data.get("margin", 0.0), f"{fieldname}.margin", lo=0.0, hi=0.49)
    vary = ctx.boolean(data.get("vary", True), f"{fieldname}.vary")
    poses = index = None
    candidates = 1000
    if sampler == "csv":
        if "file" not in data:
            ctx.fail(f"{fieldname}.file", "missing (the csv sampler reads joint values q1..qN from a file)")
        poses = _read_pose_csv(ctx.file(data["file"], f"{fieldname}.file"), robot)
        count = ctx.integer(data.get("count", len(poses)), f"{fieldname}.count", lo=1, hi=len(poses))
    else:
        if "file" in data:
            ctx.fail(f"{fieldname}.file", f"only the csv sampler reads a file (sampler is {sampler})")
        count = ctx.integer(data.get("count", default_count), f"{fieldname}.count", lo=1, hi=MAX_POSES)
    if sampler == "design":
        if "index" not in data:
            ctx.fail(f"{fieldname}.index", "missing (the design sampler needs an index, e.g. O1)")
        index = ctx.string(data["index"], f"{fieldname}.index")
        candidates = ctx.integer(data.get("candidates", 1000), f"{fieldname}.candidates", lo=count, hi=MAX_CANDIDATES)
    else:
        for key in ("index", "candidates"):
            if key in data:
                ctx.fail(f"{fieldname}.{key}", "only the design sampler takes it")
    return PoseSource(sampler, count, seed, margin, poses, index, candidates, vary)


def _bounds(ctx, value, fieldname, layout):
    """``bounds``: one number (file units of each parameter) or ``{name|kind|length|angle: b}``
    -> ``((name, bound), ...)`` in the robot file's units (what :class:`Formulation` takes).

    The base/tool frames are nuisance parameters: one number and the ``length`` / ``angle``
    groups bound the robot's error parameters only; a frame is bounded when named
    (``base_x: 5``)."""
    joint = [n for n, frame in zip(layout.names, layout.frame_mask) if not frame]
    if not isinstance(value, dict):
        b = ctx.number(value, fieldname, lo=0.0, lo_open=True)
        return tuple((n, b) for n in joint)
    keys = tuple(layout.names) + tuple(sorted({split_name(n)[0] for n in layout.names})) + ("angle", "length")
    ctx.mapping(value, fieldname, keys)
    table = {k: ctx.number(v, f"{fieldname}.{k}", lo=0.0, lo_open=True) for k, v in value.items()}
    out = []
    for n in layout.names:
        keys = (n,) + (_kind_groups(n, layout.robot) if n in joint else ())
        b = next((table[k] for k in keys if k in table), None)
        if b is not None:
            out.append((n, b))
    return tuple(out)


def _plain(value):
    """Solver options: scalars, strings, lists of those (YAML already guarantees plain data)."""
    if isinstance(value, dict):
        return tuple(sorted((str(k), _plain(v)) for k, v in value.items()))
    if isinstance(value, list):
        return tuple(_plain(v) for v in value)
    return value


def _check_solver(ctx, name, fieldname, formulation) -> str:
    """A registered, installed solver that supports ``formulation`` (:mod:`optcal.solvers`)."""
    from ..errors import SolverError
    from ..solvers import solver_class, solver_names
    from ..solvers.base import unavailable

    ctx.choice(name, fieldname, tuple(solver_names()))
    try:
        cls = solver_class(name)
    except SolverError as exc:
        ctx.fail(fieldname, str(exc).splitlines()[0])
    if formulation not in cls.supports:
        ctx.fail(fieldname, f"solver '{name}' does not support the {formulation} formulation "
                            f"(it supports: {', '.join(sorted(cls.supports))})")
    if cls.missing_modules():
        ctx.fail(fieldname, unavailable(name, cls.missing_modules()[0]))
    return name


def _check_options(ctx, name, options, fieldname) -> None:
    """Refuse ``options`` the solver ``name`` does not read, or values it would refuse."""
    from ..errors import SolverError
    from ..solvers import solver_class
    from ..solvers.base import parse_extra

    declared = solver_class(name).declared_options()
    known = sorted(declared)
    for key in options:
        if key not in known:
            ctx.fail(join(fieldname, text(key)), f"unknown option of solver '{name}' (known: "
                                                   f"{', '.join(known) or 'none'})")
    try:
        parse_extra(name, options, declared)
    except SolverError as exc:
        ctx.fail(fieldname, str(exc).splitlines()[0])


def _grid(ctx, data, layout) -> tuple:
    if not isinstance(data, list) or not data:
        ctx.fail("grid", f"expected a non-empty list of {{formulation, solver}} entries, got {show(data)}")
    if len(data) > MAX_LIST:
        ctx.fail("grid", f"{len(data)} entries, at most {MAX_LIST}")
    entries, labels = [], set()
    for i, item in enumerate(data, start=1):
        fld = f"grid[{i}]"
        ctx.mapping(item, fld, GRID_KEYS, required=("formulation", "solver"))
        form = ctx.choice(item["formulation"], f"{fld}.formulation", FORMULATIONS)
        solvers = item["solver"] if isinstance(item["solver"], list) else [item["solver"]]
        if not solvers:
            ctx.fail(f"{fld}.solver", "expected a solver name or a non-empty list of names")
        for s in solvers:
            _check_solver(ctx, s, f"{fld}.solver", form)
        lams = item.get("lambda")
        lams = lams if isinstance(lams, list) else [lams]
        if form == "regularized" and lams == [None]:
            ctx.fail(f"{fld}.lambda", "missing (regularized needs a number >= 0, gcv or lcurve, or a list)")
        if form not in ("regularized", "bounded") and lams != [None]:
            ctx.fail(f"{fld}.lambda", "only the regularized and bounded formulations take a lambda")
        parsed_lams = []
        for k, lam in enumerate(lams):
            if lam is None or (isinstance(lam, str) and lam in LAMBDA_WORDS):
                parsed_lams.append(lam)
            else:
                parsed_lams.append(ctx.number(lam, f"{fld}.lambda" + (f"[{k}]" if len(lams) > 1 else ""), lo=0.0))
        bounds = None
        if "bounds" in item:
            if form != "bounded":
                ctx.fail(f"{fld}.bounds", "only the bounded formulation takes bounds")
            bounds = _bounds(ctx, item["bounds"], f"{fld}.bounds", layout)
        elif form == "bounded":
            ctx.fail(f"{fld}.bounds", "missing (the bounded formulation needs bounds)")
        loss = ctx.choice(item.get("loss", "linear"), f"{fld}.loss", LOSSES)
        loss_scale = ctx.number(item.get("loss_scale", 1.0), f"{fld}.loss_scale", lo=0.0, lo_open=True)
        rtol = ctx.number(item["rtol"], f"{fld}.rtol", lo=0.0, lo_open=True) if "rtol" in item else None
        raw_options = item.get("options") or {}
        ctx.mapping(raw_options, f"{fld}.options", tuple(raw_options) if isinstance(raw_options, dict) else ())
        for s in solvers:
            _check_options(ctx, s, raw_options, f"{fld}.options")
        options = _plain(raw_options)
        base_label = ctx.string(item["label"], f"{fld}.label") if "label" in item else form
        for lam in parsed_lams:
            for s in solvers:
                label = base_label
                if lam is not None and len(parsed_lams) > 1 or isinstance(lam, str):
                    label += f"(lambda={lam:g})" if isinstance(lam, float) else f"(lambda={lam})"
                label += f"/{s}"
                if label in labels:
                    ctx.fail(f"{fld}", f"duplicate grid entry '{label}' (give a distinct 'label')")
                labels.add(label)
                entries.append(GridEntry(label, form, s, lam, bounds, loss, loss_scale, rtol, options))
    return tuple(entries)


def _sweep(ctx, data):
    if data is None:
        return None, (Case("base"),)
    ctx.mapping(data, "sweep", SWEEPS)
    if len(data) != 1:
        ctx.fail("sweep", f"expected exactly one of {', '.join(SWEEPS)}")
    key, values = next(iter(data.items()))
    if not isinstance(values, list) or not values or len(values) > MAX_LIST:
        ctx.fail(f"sweep.{key}", f"expected a non-empty list (at most {MAX_LIST} values), got {show(values)}")
    cases = []
    for k, v in enumerate(values):
        fld = f"sweep.{key}[{k}]"
        if key == "noise_scale":
            s = ctx.number(v, fld, lo=0.0)
            cases.append(Case(f"noise_scale={s:g}", noise_scale=s))
        else:
            c = ctx.integer(v, fld, lo=1)
            cases.append(Case(f"calibration_poses={c}", calibration_poses=c))
    if len({c.label for c in cases}) != len(cases):
        ctx.fail(f"sweep.{key}", "duplicate values")
    return key, tuple(cases)


def _measured(ctx, data, robot, measure, fieldname="calibration.measurements") -> Measured:
    """Measurements from a CSV (:func:`optcal.data.csv_io.read_measurements_csv`); ``mapping`` is
    an inline column mapping or the path of a mapping file (relative to the problem file)."""
    from ..data.csv_io import ColumnMapping, load_mapping, read_measurements_csv

    ctx.mapping(data, fieldname, ("file", "holdout", "mapping"), required=("file",))
    path = ctx.file(data["file"], f"{fieldname}.file")
    holdout = ctx.number(data.get("holdout", 0.25), f"{fieldname}.holdout", lo=0.0, lo_open=True, hi=0.9)
    mapping = None
    try:
        if isinstance(data.get("mapping"), dict):
            mapping = ColumnMapping.from_dict(data["mapping"], source=f"{ctx.path} ({fieldname}.mapping)")
        elif data.get("mapping") is not None:
            mapping = load_mapping(ctx.file(data["mapping"], f"{fieldname}.mapping"))
        ms = read_measurements_csv(path, robot, mapping)
    except DataError as exc:
        raise ProblemError(str(exc).splitlines()[0]) from None
    rot = None if ms.rotations is None else tuple(tuple(float(v) for v in R.reshape(9))
                                                  for R in np.asarray(ms.rotations))
    if measure == "pose" and rot is None:
        ctx.fail(f"{fieldname}.file", "pose identification needs orientation columns in the file")
    if len(ms.q) < 4:
        ctx.fail(f"{fieldname}.file", f"{len(ms.q)} measurements: too few to calibrate and validate")
    return Measured(tuple(tuple(float(v) for v in q) for q in ms.q),
                    tuple(tuple(float(v) for v in y) for y in ms.positions), rot, str(path), holdout)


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
    if not isinstance(value, list) or not value:
        ctx.fail("keep", f"expected a non-empty list of parameter names, got {show(value)}")
    for k, name in enumerate(value):
        if name not in layout.names:
            ctx.fail(f"keep[{k}]", f"unknown parameter {show(name)} (known: {', '.join(layout.names)})")
    return tuple(value)


def _check_pose_counts(ctx, robot, measure, base, tool, count, cases, measured) -> None:
    """Every calibration set must give at least as many equations as parameters (as identify)."""
    n = ParameterLayout.for_robot(robot, base=base, tool=tool).n
    rows = 3 if measure == "position" else 6
    need = -(-n // rows)
    field_counts = [("calibration.count", count)] if not measured else []
    field_counts += [("sweep.calibration_poses", c.calibration_poses) for c in cases if c.calibration_poses]
    for fieldname, k in field_counts:
        if k * rows < n:
            ctx.fail(fieldname, f"{k} poses x {rows} {measure} rows = {k * rows} equations < {n} parameters "
                                f"(use at least {need} poses)")


def parse_problem(doc, path="<problem>", *, check_pose_counts: bool = True) -> StudySpec:
    """Validate a parsed problem document (see :func:`load_problem`).

    ``check_pose_counts=False`` leaves the "enough equations for every parameter" check to the
    caller (a study that identifies only the reduced set checks against that instead).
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
    if not isinstance(description, str):
        ctx.fail("description", f"expected a string, got {show(description)}")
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
        measured = _measured(ctx, cal["measurements"], robot, measure)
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
        calibration = _poses(ctx, cal, "calibration", robot, 60)
        validation = _poses(ctx, doc.get("validation"), "validation", robot, 60)
        true_errors = _true_errors(ctx, doc.get("true_errors"), layout)
    noise = _noise(ctx, doc.get("noise"), robot, measure)
    grid = _grid(ctx, doc["grid"], layout)
    iterations = ctx.integer(doc.get("iterations", 20), "iterations", lo=1, hi=10_000)
    tolerance = (ctx.number(doc["tolerance"], "tolerance", lo=0.0, lo_open=True)
                 if doc.get("tolerance") is not None else None)
    trials = ctx.integer(doc.get("trials", 1), "trials", lo=1, hi=MAX_TRIALS)
    seed = ctx.integer(doc.get("seed", 0), "seed", lo=0, hi=MAX_SEED)
    backend = resolve_backend(ctx.choice(doc.get("backend", "auto"), "backend", BACKENDS), robot)  # once, here
    sweep_key, cases = _sweep(ctx, doc.get("sweep"))
    if sweep_key == "calibration_poses" and measured is not None:
        ctx.fail("sweep.calibration_poses", "not available with measured data")
    report = ctx.mapping(doc.get("report", {}) or {}, "report", ("figures", "history_trials"))
    figures = ctx.boolean(report.get("figures", True), "report.figures")
    history_trials = ctx.integer(report.get("history_trials", 20), "report.history_trials", lo=0, hi=MAX_TRIALS)
    analysis = ctx.choice(doc.get("analysis", "study"), "analysis", ANALYSES)
    ref = doc.get("reference") or {}
    if not isinstance(ref, dict):
        ctx.fail("reference", f"expected a mapping of name: number, got {show(ref)}")
    reference = tuple((ctx.string(k, f"reference.{text(k)}"), ctx.number(v, f"reference.{text(k)}"))
                      for k, v in ref.items())
    cal_layout = layout if params == "all" and fix is None else layout.select(params, fix)
    keep = _keep(ctx, doc.get("keep"), cal_layout)
    if check_pose_counts:
        _check_pose_counts(ctx, robot, measure, base, tool, calibration.count, cases, measured is not None)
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
        if value is not None and not (isinstance(value, str) and value.strip()):
            ctx.fail(key, f"expected a name list (all, offsets, frames or NAME,...), got {show(value)}")
        out.append(value)
    try:
        layout.select(out[0], out[1], params_field=ctx.loc("params"), fix_field=ctx.loc("fix"))
    except ModelError as exc:
        raise ProblemError(str(exc)) from None
    return out[0], out[1]
