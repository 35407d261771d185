"""Problem files: the ``grid`` of (formulation, solver) entries and the ``sweep``. Part of
:mod:`optcal.study.schema`.
"""
from __future__ import annotations

from ..checks import join, text
from ..errors import SolverError
from ..limits import MAX_LIST
from ..model.layout import split_name
from ..problem.formulation import KINDS as FORMULATIONS
from ..problem.formulation import LAMBDA_METHODS as LAMBDA_WORDS
from ..problem.formulation import LOSSES
from ..solvers import solver_class, solver_names
from ..solvers.base import parse_extra, unavailable
from .schema_noise import kind_groups
from .spec import Case, GridEntry

GRID_KEYS = ("formulation", "solver", "label", "lambda", "bounds", "loss", "loss_scale", "rtol",
             "options")
SWEEPS = ("noise_scale", "calibration_poses")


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
        keys = (n,) + (kind_groups(n, layout.robot) if n in joint else ())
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


def parse_grid(ctx, data, layout) -> tuple:
    """``grid: [{formulation, solver, ...}, ...]`` -> tuple of :class:`GridEntry` (one per lambda and solver)."""
    ctx.items(data, "grid", maximum=MAX_LIST, what="{formulation, solver} entries")
    entries, labels = [], set()
    for i, item in enumerate(data, start=1):
        fld = f"grid[{i}]"
        ctx.mapping(item, fld, GRID_KEYS, required=("formulation", "solver"))
        form = ctx.choice(item["formulation"], f"{fld}.formulation", FORMULATIONS)
        solvers = item["solver"] if isinstance(item["solver"], list) else [item["solver"]]
        ctx.items(solvers, f"{fld}.solver", maximum=MAX_LIST, what="solver names")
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


def parse_sweep(ctx, data):
    """``sweep: {noise_scale | calibration_poses: [values]}`` -> ``(key, cases)``."""
    if data is None:
        return None, (Case("base"),)
    ctx.mapping(data, "sweep", SWEEPS)
    if len(data) != 1:
        ctx.fail("sweep", f"expected exactly one of {', '.join(SWEEPS)}")
    key, values = next(iter(data.items()))
    ctx.items(values, f"sweep.{key}", maximum=MAX_LIST)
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
