"""Problem files: where the poses come from (``calibration``, ``validation``) and measured data
(``calibration.measurements``). Part of :mod:`optcal.study.schema`.
"""
from __future__ import annotations

import numpy as np

from ..data.csv_io import ColumnMapping, load_mapping, read_measurements_csv
from ..data.poses_csv import read_poses_csv
from ..errors import DataError, ProblemError
from ..limits import MAX_CANDIDATES, MAX_POSES, MAX_SEED
from ..measurement_types.registry import rotation_rows
from .spec import Measured, PoseSource

SAMPLERS = ("uniform", "csv", "design")


def _read_pose_csv(path, robot) -> tuple:
    """Joint vectors ``(M, N)`` (internal units) of a pose file (:mod:`optcal.data.poses_csv`)."""
    try:
        Q = read_poses_csv(path, robot)
    except DataError as exc:
        raise ProblemError(str(exc).splitlines()[0]) from None
    return tuple(tuple(float(v) for v in q) for q in Q)


def parse_poses(ctx, data, fieldname, robot, default_count) -> PoseSource:
    """``calibration`` / ``validation``: ``{count, sampler, seed, margin, file, index, candidates, vary}``."""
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


def parse_measured(ctx, data, robot, measure, fieldname="calibration.measurements") -> Measured:
    """Measurements from a CSV (:func:`optcal.data.csv_io.read_measurements_csv`); ``mapping`` is
    an inline column mapping or the path of a mapping file (relative to the problem file)."""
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
    if rotation_rows(measure) and rot is None:
        ctx.fail(f"{fieldname}.file", "pose identification needs orientation columns in the file")
    if len(ms.q) < 4:
        ctx.fail(f"{fieldname}.file", f"{len(ms.q)} measurements: too few to calibrate and validate")
    return Measured(tuple(tuple(float(v) for v in q) for q in ms.q),
                    tuple(tuple(float(v) for v in y) for y in ms.positions), rot, str(path), holdout)
