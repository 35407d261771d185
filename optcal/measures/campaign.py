"""Campaign files: several measurement blocks in one fit (docs/spec.md, "Campaign files").

::

    sigma: 0.0001                 # optional: the default sigma of a block without one
    blocks:
      - {type: pivot, file: hole_0.csv, point: s0}
      - {type: pivot, file: hole_1.csv, point: s1}
      - {type: distance, between: [s0, s1], length: 0.050, sigma: 0.0001}

Paths are relative to the campaign file; lengths in the robot's length unit unless a block says
``unit: m|mm``. Common block fields: ``type`` (a name of :data:`optcal.measurement_types.registry.TYPES`),
``file``, ``sigma`` (standard deviation of a residual row, length unit), ``unit``, ``mapping``
(position and pose: a column mapping file, :mod:`optcal.data.csv_io`), ``session`` (the
measurement session: its own base, and tool, frame; :mod:`optcal.measures.sessions`), ``missing``
(``allowed``: empty cells are missing readings, for position, pose and markers), ``joints`` (the
joint columns, default ``q1..qN``). Weights: every row of a block is divided by its ``sigma``; a
block without one takes the campaign's ``sigma``, else the smallest stated one, else 1 (unit
weights, as a CSV).

Every error is one line naming the campaign file, the block (1-based) and the field, or the
block's file, row and column.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..checks import Checks, show
from ..errors import ProblemError, where
from ..data.csv_io import load_mapping
from ..io_yaml import safe_load_yaml
from ..model.joint_terms import parse_joint_side
from ..measurement_types.base import Block
from ..measurement_types.registry import TYPES, measure_type
from .campaign_path import KIND, is_campaign_path  # noqa: F401 (is_campaign_path: re-exported)
from .table import LENGTH_UNITS, BlockTable

COMMON_FIELDS = ("type", "file", "sigma", "unit", "missing", "session", "joint_side")
MAX_BLOCKS = 1000
SESSION_NAME = re.compile(r"[A-Za-z0-9_]{1,64}")


@dataclass
class Campaign:
    """A read campaign: its blocks and the nuisance entities they name (in first-use order)."""

    path: str
    blocks: list
    entities: dict = field(default_factory=dict)  # key (kind, name) -> Entity
    kind: str = KIND  # what ``path`` is in messages ('measurement file' for identify A.csv B.csv --sessions)

    def blocks_of(self, key) -> list:
        return [b for b in self.blocks if key in b.entities]


def _block_where(path, i, type_name, fieldname=None) -> str:
    loc = f"{where(KIND, path)}, block {i + 1}" + (f" ({type_name})" if type_name else "")
    return loc + (f", field '{fieldname}'" if fieldname else "")


class SpecCheck:
    """Block ``i`` of campaign file ``path`` as a type's ``check(spec, at)`` sees it: one-line
    errors naming the file, the block and the field (:meth:`MeasureType.check
    <optcal.measurement_types.base.MeasureType.check>`)."""

    def __init__(self, path, i: int, type_name: str):
        self.path, self.i, self.type_name = path, i, type_name
        self.checks = Checks(KIND, path, ProblemError)

    def where(self, fieldname=None) -> str:
        return _block_where(self.path, self.i, self.type_name, fieldname)

    def fail(self, fieldname, message: str):
        raise ProblemError(f"{self.where(fieldname)}: {message}")

    def number(self, value, fieldname, positive: bool = False) -> float:
        """``value`` as a finite float (``> 0`` with ``positive``)."""
        return _num(value, self.where(fieldname), positive)

    def key(self, fieldname) -> str:
        """The field's path for :class:`~optcal.checks.Checks` messages (``blocks[1].known``)."""
        return f"blocks[{self.i}].{fieldname}"


def load_campaign(path, robot) -> Campaign:
    """Read and check a campaign file for ``robot`` (see the module docstring).

    Raises
    ------
    ProblemError, DataError
        One line naming the file, the block and the field (or the row and column).
    """
    data = safe_load_yaml(path, KIND, ProblemError)
    top = Checks(KIND, path, ProblemError)
    data = top.mapping(data, None, ("blocks", "sigma", "name"), ("blocks",))
    raw = top.items(data["blocks"], "blocks", maximum=MAX_BLOCKS)
    if not raw:
        top.fail("blocks", "no block (a campaign needs at least one)")
    default_sigma = top.positive(data["sigma"], "sigma") if "sigma" in data else None
    specs = [_check_spec(path, i, b, robot) for i, b in enumerate(raw)]
    stated = [s["sigma"] * _length_factor(s, robot) for s in specs if "sigma" in s]
    if default_sigma is None:
        default_sigma = min(stated) if stated else 1.0
    campaign = Campaign(str(path), [])
    for i, spec in enumerate(specs):
        campaign.blocks.append(_read_block(path, i, spec, robot, default_sigma, campaign))
    return campaign


def _check_spec(path, i, spec, robot) -> dict:
    if not isinstance(spec, dict):
        raise ProblemError(f"{_block_where(path, i, None)}: expected a mapping with 'type', got {show(spec)}")
    name = spec.get("type")
    if name not in TYPES:
        raise ProblemError(f"{_block_where(path, i, None, 'type')}: unknown block type {show(name)} "
                           f"(expected one of {', '.join(TYPES)})")
    mt = measure_type(name)
    at = SpecCheck(path, i, name)
    loc = at.where
    allowed = COMMON_FIELDS + tuple(mt.fields)
    for key in spec:
        if key not in allowed:
            raise ProblemError(f"{loc(str(key))}: unknown field (a {name} block takes {', '.join(allowed)})")
    for key in getattr(mt, "required", ("file",) if mt.needs_joints else ()):
        if key not in spec:
            raise ProblemError(f"{loc(key)}: required field missing")
    if not mt.needs_joints and "file" in spec:
        raise ProblemError(f"{loc('file')}: a {name} block reads no file")
    out = dict(spec)
    if "sigma" in spec:
        out["sigma"] = _num(spec["sigma"], loc("sigma"), positive=True)
    if "unit" in spec and spec["unit"] not in LENGTH_UNITS:
        raise ProblemError(f"{loc('unit')}: expected m or mm, got {show(spec['unit'])}")
    if "missing" in spec:
        if spec["missing"] not in ("allowed", "none"):
            raise ProblemError(f"{loc('missing')}: expected 'allowed' or 'none', got {show(spec['missing'])}")
        if spec["missing"] == "allowed" and not mt.missing_allowed:
            some = ", ".join(n for n in TYPES if measure_type(n).missing_allowed)
            raise ProblemError(f"{loc('missing')}: a {name} block has no optional readings (only {some} blocks do)")
    if "joints" in spec:
        js = spec["joints"]
        if not isinstance(js, list) or len(js) != robot.n_joints or not all(isinstance(j, str) for j in js):
            raise ProblemError(f"{loc('joints')}: expected {robot.n_joints} column names, got {show(js)}")
    if "session" in spec and not (isinstance(spec["session"], str) and SESSION_NAME.fullmatch(spec["session"])):
        raise ProblemError(f"{loc('session')}: expected a name (letters, digits, _), got {show(spec['session'])}")
    if "joint_side" in spec:  # the session's joint encoders (optcal.measures.sessions)
        parse_joint_side(spec["joint_side"], loc("joint_side"))
    if "point" in spec or "plane" in spec:
        key = "point" if "point" in spec else "plane"
        if not isinstance(spec[key], str) or not spec[key].isidentifier():
            raise ProblemError(f"{loc(key)}: expected a name (letters, digits, _), got {show(spec[key])}")
    return mt.check(out, at)


def _num(value, loc, positive=False) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)
    if not ok or (positive and not value > 0):
        raise ProblemError(f"{loc}: expected a finite number{' > 0' if positive else ''}, got {show(value)}")
    return float(value)


def _read_block(path, i, spec, robot, default_sigma, campaign) -> Block:
    mt = measure_type(spec["type"])
    label = f"block {i + 1} ({mt.name}) of {where(KIND, path)}"
    if mt.needs_joints:
        file = Checks(KIND, path, ProblemError).file(spec["file"], f"blocks[{i}].file")
        mapping = (load_mapping(Checks(KIND, path, ProblemError).file(spec["mapping"], f"blocks[{i}].mapping"))
                   if "mapping" in spec else None)
        table = BlockTable(file, label, spec.get("missing") == "allowed", mapping)
        source = str(file)
    else:
        table, source = None, str(path)
    Q, Y, mask = mt.read(table, spec, robot)
    Y = np.where(np.isfinite(Y), Y, 0.0)  # a missing cell (weight 0 below) must not reach a residual as NaN
    if Q is None:
        Q = np.zeros((len(Y), robot.n_joints))
    if len(Q) < mt.min_rows(spec):
        raise ProblemError(f"{_block_where(path, i, mt.name, 'file')}: {len(Q)} rows, a {mt.name} block needs "
                           f"at least {mt.min_rows(spec)}{mt.why_rows}")
    sigma = spec["sigma"] * _length_factor(spec, robot) if "sigma" in spec else default_sigma
    w = np.full(mask.shape, 1.0 / sigma)
    if getattr(mt, "rotation_rows", None) is not None:  # rotation rows (a pose's): the rotation scale
        sr = spec.get("sigma_rotation")
        w[:, mt.rotation_rows] *= sigma / float(sr) if sr is not None else robot.characteristic_length()
    w[~mask] = 0.0
    if mt.needs_joints and not np.any(w):
        raise ProblemError(f"{_block_where(path, i, mt.name, 'file')}: every reading is missing")
    keys = []
    for ent in mt.entities(spec):
        if mt.refers is not None and ent.key not in campaign.entities:
            known = [n for k, n in campaign.entities if k == ent.kind]
            raise ProblemError(f"{_block_where(path, i, mt.name, mt.refers)}: unknown {ent.kind} '{ent.name}' "
                               f"({ent.kind}s of the blocks before it: {', '.join(known) or 'none'})")
        campaign.entities.setdefault(ent.key, ent)
        keys.append(ent.key)
    return Block(mt, i, spec, source, np.asarray(Q, dtype=float), np.asarray(Y, dtype=float), w, keys, sigma,
                 _block_where(path, i, mt.name))


def _length_factor(spec, robot) -> float:
    """Robot length units per unit of the block's lengths (its ``unit``, else the robot's)."""
    unit = spec.get("unit")
    return 1.0 if unit is None else LENGTH_UNITS[unit] / robot.meters_per_length_unit

