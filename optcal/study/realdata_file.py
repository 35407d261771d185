"""The ``kind: real_data`` problem file: its fields (README, "Real-data problem files") checked
into a :class:`RealStudySpec` (:func:`parse_real_study`); run by :mod:`optcal.study.realdata`."""
from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

from ..checks import Checks
from ..errors import ProblemError
from ..limits import MAX_LIST, MAX_SEED
from ..model import ParameterLayout, load_robot
from ..model.layout import BASE_NAMES, TOOL_NAMES

KIND = "problem file"
TOP_KEYS = ("name", "kind", "description", "robot", "chain", "limit_margin", "data", "mapping", "measures",
            "initial_frames", "rotation_scale", "iterations", "cross_validation", "models", "reference", "keep")
MODEL_KEYS = ("label", "parameters", "formulation", "solver", "lambda", "prior", "bounds", "loss", "loss_scale")
PARAMETER_SETS = ("frames", "offsets", "all")
FORMULATIONS = ("full", "reduced", "constrained", "regularized", "bounded")
FRAME_NAMES = BASE_NAMES + TOOL_NAMES


@dataclasses.dataclass(frozen=True)
class ModelSpec:
    """One model of a real-data study (validated)."""

    label: str
    parameters: str
    formulation: str
    solver: str
    lam: object = None              # None, float, or {"grid": tuple, "folds": int}
    bounds: object = None           # None or {"length": b, "angle": b}
    prior: object = None            # None or {"length": sigma, "angle": sigma}
    loss: str = "linear"
    loss_scale: float = 1.0
    keep: tuple | None = None       # the study's keep: (redundancy preference)


@dataclasses.dataclass(frozen=True)
class RealStudySpec:
    """A validated ``kind: real_data`` problem file."""

    name: str
    description: str
    robot_path: Path
    data_path: Path
    mapping: object
    measures: tuple
    initial_frames: str
    rotation_scale: object          # 'auto' or float
    iterations: int
    loo: bool
    kfold: int | None
    seed: int
    models: tuple
    reference: dict
    path: Path = Path("<problem>")
    keep: tuple | None = None
    chain: str | None = None        # URDF robots: 'BASE_LINK:TIP_LINK'
    limit_margin: float = 0.0       # joint values this far beyond the limits are accepted (robot units)


def _model(path, k, m):
    f = f"models[{k}]"
    c = Checks(KIND, path, ProblemError)
    c.mapping(m, f, MODEL_KEYS)
    label = m.get("label")
    if not isinstance(label, str) or not label.strip():
        c.fail(f"{f}.label", f"expected a non-empty string, got {label!r}")
    params = c.choice(m.get("parameters", "all"), f"{f}.parameters", PARAMETER_SETS)
    form = c.choice(m.get("formulation", "reduced"), f"{f}.formulation", FORMULATIONS)
    solver = m.get("solver", "ipopt" if form == "bounded" else "gauss-newton")
    if not isinstance(solver, str):
        c.fail(f"{f}.solver", f"expected a solver name, got {solver!r}")
    lam = m.get("lambda")
    if lam is not None:
        if form not in ("regularized", "bounded"):
            c.fail(f"{f}.lambda", "only regularized and bounded take a lambda")
        if isinstance(lam, dict):
            c.mapping(lam, f"{f}.lambda", ("grid", "folds"))
            grid = c.items(lam.get("grid"), f"{f}.lambda.grid", maximum=MAX_LIST, what="numbers")
            grid = tuple(c.positive(v, f"{f}.lambda.grid") for v in grid)
            lam = {"grid": grid, "folds": c.integer(lam.get("folds", 5), f"{f}.lambda.folds", lo=2)}
        else:
            if isinstance(lam, bool) or not isinstance(lam, (int, float)) or not math.isfinite(lam) or lam < 0:
                c.fail(f"{f}.lambda", f"expected a number >= 0 or {{grid, folds}}, got {lam!r}")
            lam = float(lam)
    prior = m.get("prior")
    if prior is not None:
        if form != "regularized":
            c.fail(f"{f}.prior", "only the regularized formulation takes a prior")
        if lam is not None:
            c.fail(f"{f}.prior", "give lambda or prior, not both")
        if not isinstance(prior, dict) or set(prior) != {"length", "angle"}:
            c.fail(f"{f}.prior", f"expected {{length: sigma, angle: sigma}}, got {prior!r}")
        prior = {k: c.positive(v, f"{f}.prior.{k}") for k, v in prior.items()}
    elif form == "regularized" and lam is None:
        c.fail(f"{f}.lambda", "required for the regularized formulation (or give a prior)")
    bounds = m.get("bounds")
    if form == "bounded":
        if not isinstance(bounds, dict) or set(bounds) - {"length", "angle"} or not bounds:
            c.fail(f"{f}.bounds", f"expected {{length: b, angle: b}}, got {bounds!r}")
        bounds = {k: c.positive(v, f"{f}.bounds.{k}") for k, v in bounds.items()}
    elif bounds is not None:
        c.fail(f"{f}.bounds", "only the bounded formulation takes bounds")
    loss = m.get("loss", "linear")
    if loss not in ("linear", "huber", "cauchy"):
        c.fail(f"{f}.loss", f"expected linear, huber or cauchy, got {loss!r}")
    scale = c.positive(m["loss_scale"], f"{f}.loss_scale") if "loss_scale" in m else 1.0
    if loss != "linear" and "loss_scale" not in m:
        c.fail(f"{f}.loss_scale", "required with a robust loss (robot length unit)")
    if params == "frames" and form not in ("full", "reduced"):
        c.fail(f"{f}.formulation", "frames-only models use full or reduced")
    return ModelSpec(label.strip(), params, form, solver, lam, bounds, prior, loss, scale)


def parse_real_study(doc, path) -> RealStudySpec:
    """Validate a ``kind: real_data`` problem document (see the module docstring).

    Raises
    ------
    ProblemError
        One line naming the file and the field.
    """
    path = Path(path)
    c = Checks(KIND, path, ProblemError)
    if not isinstance(doc, dict):
        c.fail(None, f"expected a mapping at the top level, got {type(doc).__name__}")
    c.mapping(doc, None, TOP_KEYS, required=("robot", "data", "models"))
    if doc.get("kind") != "real_data":
        c.fail("kind", f"expected real_data, got {doc.get('kind')!r}")

    def file(key):
        v = doc[key]
        if not isinstance(v, str) or not v:
            c.fail(key, f"expected a file path, got {v!r}")
        p = Path(os.path.normpath(path.parent / v)) if not Path(v).is_absolute() else Path(v)
        if not p.is_file():
            c.fail(key, f"file not found: {p}")
        return p

    measures = doc.get("measures", ["position"])
    if not isinstance(measures, list) or not measures or any(m not in ("position", "pose") for m in measures):
        c.fail("measures", f"expected a list of position/pose, got {measures!r}")
    init = doc.get("initial_frames", "hand_eye")
    if init not in ("hand_eye", "nominal"):
        c.fail("initial_frames", f"expected hand_eye or nominal, got {init!r}")
    rs = doc.get("rotation_scale", "auto")
    if rs != "auto":
        rs = c.positive(rs, "rotation_scale")
    iters = doc.get("iterations", 50)
    if isinstance(iters, bool) or not isinstance(iters, int) or not 1 <= iters <= 10000:
        c.fail("iterations", f"expected an integer in 1..10000, got {iters!r}")
    cv = doc.get("cross_validation", {"loo": True})
    if not isinstance(cv, dict):
        c.fail("cross_validation", f"expected {{loo, kfold, seed}}, got {cv!r}")
    c.mapping(cv, "cross_validation", ("loo", "kfold", "seed"))
    loo = c.boolean(cv.get("loo", True), "cross_validation.loo")
    kfold = cv.get("kfold")
    if kfold is not None:
        kfold = c.integer(kfold, "cross_validation.kfold", lo=2)
    if not loo and kfold is None:
        c.fail("cross_validation", "enable loo or give kfold")
    seed = c.integer(cv.get("seed", 0), "cross_validation.seed", lo=0, hi=MAX_SEED)
    models = doc["models"]
    if not isinstance(models, list) or not models:
        c.fail("models", "expected a non-empty list of models")
    keep = doc.get("keep")
    if keep is not None:
        if not isinstance(keep, list) or not keep:
            c.fail("keep", f"expected a non-empty list of parameter names, got {keep!r}")
        known = ParameterLayout.for_robot(load_robot(file("robot")), base=True, tool=True).names
        for k, name in enumerate(keep):
            if name not in known:
                c.fail(f"keep[{k}]", f"unknown parameter {name!r} (known: {', '.join(known)})")
        keep = tuple(keep)
    specs = tuple(dataclasses.replace(_model(path, k, m), keep=keep) for k, m in enumerate(models))
    labels = [m.label for m in specs]
    for k, lab in enumerate(labels):
        if lab in labels[:k]:
            c.fail(f"models[{k}].label", f"duplicated label {lab!r}")
    ref = doc.get("reference", {}) or {}
    if not isinstance(ref, dict):
        c.fail("reference", f"expected a mapping of name: number, got {ref!r}")
    for k, v in ref.items():
        c.positive(v, f"reference.{k}")
    name = doc.get("name", path.stem)
    if not isinstance(name, str) or not name.strip():
        c.fail("name", f"expected a non-empty string, got {name!r}")
    desc = doc.get("description", "")
    if not isinstance(desc, str):
        c.fail("description", f"expected a string, got {desc!r}")
    mapping = doc.get("mapping")
    if mapping is not None and not isinstance(mapping, (dict, str)):
        c.fail("mapping", f"expected a column mapping block or a mapping file path, got {mapping!r}")
    chain = doc.get("chain")
    if chain is not None and (not isinstance(chain, str) or chain.count(":") != 1):
        c.fail("chain", f"expected BASE_LINK:TIP_LINK (URDF robots), got {chain!r}")
    margin = doc.get("limit_margin", 0.0)
    if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not 0.0 <= margin < 1e9:
        c.fail("limit_margin", f"expected a number >= 0 (robot units), got {margin!r}")
    return RealStudySpec(name.strip(), desc, file("robot"), file("data"), mapping, tuple(measures),
                         init, rs, iters, loo, kfold, seed, specs, {k: float(v) for k, v in ref.items()}, path,
                         keep, chain, float(margin))
