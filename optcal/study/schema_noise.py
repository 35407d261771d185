"""Problem files: the random quantities (``noise``, ``true_errors``) and their distributions.

Each is ``{distribution: uniform|normal, half_width|low+high|sigma, mean, unit}`` (one number
or one per axis), read into internal units (lengths in the robot's length unit, angles in
radians) as a :class:`~optcal.study.spec.Distribution`. Part of :mod:`optcal.study.schema`.
"""
from __future__ import annotations

import math

import numpy as np

from ..checks import join
from ..measurement_types.registry import rotation_rows
from ..model.layout import is_angle, split_name
from .spec import Distribution, NoiseModel, TrueErrors

DISTRIBUTIONS = ("uniform", "normal", "gaussian")  # gaussian = normal
LENGTH_UNITS = {"mm": 1.0, "m": 1000.0}          # value in mm per unit
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}  # value in rad per unit


def _floats(a) -> tuple:
    return tuple(float(v) for v in np.ravel(a))


def _axes(ctx, value, fieldname, dim, *, lo=None):
    """One number or a list of ``dim`` numbers -> tuple of ``dim`` floats."""
    if isinstance(value, (list, tuple)):
        ctx.items(value, fieldname, length=dim, what="numbers (or one number for all)")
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


def parse_noise(ctx, data, robot, measure) -> NoiseModel:
    """``noise: {joint, measurement, rotation}`` (each a distribution) -> :class:`NoiseModel`."""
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
        if not rotation_rows(measure):
            ctx.fail("noise.rotation", "rotation noise needs 'measure: pose'")
        rotation = _distribution(ctx, data["rotation"], "noise.rotation", 3, np.ones(3), units=ANGLE_UNITS)
    return NoiseModel(joint, position, rotation)


def kind_groups(name: str, robot=None) -> tuple[str, ...]:
    """Keys that may give a value for parameter ``name``: its kind, then 'angle'/'length'
    (``robot``: a joint-origin ``.offset`` is an angle only on a revolute joint)."""
    return (split_name(name)[0], "angle" if is_angle(name, robot) else "length")


def parse_true_errors(ctx, data, layout) -> TrueErrors:
    """``true_errors: {values: {name: v}} | {random: {kind: distribution}}`` -> :class:`TrueErrors`."""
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
        d = next((parsed[k] for k in kind_groups(name, layout.robot) if k in parsed), None)
        dists.append(None if d is None else
                     Distribution(d.kind, _floats(np.asarray(d.center) / f), _floats(np.asarray(d.spread) / f)))
    return TrueErrors(random=tuple(dists))
