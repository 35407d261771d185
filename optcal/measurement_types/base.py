"""What a measurement type is: the interface every module of :mod:`optcal.measurement_types` implements.

A campaign (:mod:`optcal.measures.campaign`) is a list of **blocks**; each block has one type
(``position``, ``pose``, ``pivot``, ``distance``, ``plane``, ``markers``) and holds ``M``
observations (rows of its file; a ``distance`` block has one). A type declares

* ``rows(spec)``: residual rows per observation (3 for a point, 1 for a plane contact, ...);
* ``residual(T, nu, y, spec)``: the residual of one observation, ONCE, as a CasADi expression of
  the end frame ``T`` (SX 4x4, base and tool frames included: ``T = T_base_tool(q, p)``), the
  block's nuisance unknowns ``nu`` (SX, the concatenation of its :class:`Entity` values) and the
  observation's data ``y`` (SX, ``y_width`` values). The fast evaluation (generated C over
  fixed-size blocks, :mod:`optcal.measures.evaluate`) and every Jacobian come from it by AD;
* ``entities(spec)``: the nuisance unknowns it uses (fixed points, planes, marker offsets),
  shared by name across blocks (a ``distance`` names the points of two ``pivot`` blocks);
* ``start_parts(entity, parts)``: a closed-form start of an entity from the blocks using it and
  their nominal end frames, ``parts = [(block, T0 (M, 4, 4)), ...]`` (pivot centre = mean tool
  point, plane = SVD fit, marker offsets = least squares): its value ``(k,)``, or ``(value,
  frame)`` when the entity carries reference data the residual reads as the blocks' ``y`` (a
  plane's start normal and tangent basis);
* ``carries_length``: whether its data fix the length scale (a tracker's coordinates, a known
  distance or plane offset), and ``world_fixed``: whether its data are tied to the robot's base
  frame (a tracker, a known plane) rather than only to unknown points and planes;
* ``read(...)``: its data columns and checks (:mod:`optcal.measures.table`);
* ``check(spec, at)``: its own fields checked (``at``: the block's location, one-line errors,
  :class:`optcal.measures.campaign.SpecCheck`); ``structure(spec)`` / ``spec_of(key)``: what its
  residual expression depends on (the cache key of the generated code) and a spec of that shape;
  ``point_rows``: its rows are points in the base frame (3 per point); ``refers``: the field
  naming entities that blocks before it define (a distance's ``between``); ``why_rows``;
* what callers ask instead of its name: ``has_rotation``, its observations carry rotation rows
  (a pose's, radians, after the 3 rows of the tool point; a measurement set's ``rotations``);
  ``tool_reading``, its data are the tool point ``y[0:3]`` (and, with ``has_rotation``, the tool
  rotation ``y[3:12]``, column-major) in the measurement frame, as a CSV gives them (the session
  frames start in closed form on these blocks); ``sees_orientation``, one observation sees the
  measurement frame's orientation (a pose's rotation, a markers block's points on the tool), so
  a session of such blocks needs no three non-collinear points.

Nothing outside a type's module branches on its name: adding a type is a module defining a
:class:`MeasureType` subclass and one line in :data:`optcal.measurement_types.registry.TYPES`
(``tests/measures/test_new_type.py`` adds a ``sphere`` type that way).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Entity:
    """A nuisance unknown shared by name: ``kind`` 'point' | 'plane' | 'marker'.

    Attributes
    ----------
    names : tuple of str
        Parameter names (``point_s0_x`` ...), shape ``(k,)``.
    angle : tuple of bool
        True for dimensionless / angle parameters (plane tilts), ``(k,)``.
    frame : ndarray or None
        Fixed reference data of the entity (a plane's start normal ``n0`` and tangent basis
        ``u, v``, ``(9,)``), passed to the residual as observation data.
    """

    kind: str
    name: str
    names: tuple
    angle: tuple
    frame: np.ndarray | None = None

    @property
    def key(self) -> tuple:
        return (self.kind, self.name)

    @property
    def size(self) -> int:
        return len(self.names)


def point_entity(name: str) -> Entity:
    """An unknown fixed point (socket, cone, seat) ``point_<name>_x|y|z`` in the base frame."""
    return Entity("point", name, tuple(f"point_{name}_{c}" for c in "xyz"), (False,) * 3)


def marker_entity(name: str) -> Entity:
    """An unknown marker offset ``marker_<name>_x|y|z`` in the robot's end frame."""
    return Entity("marker", name, tuple(f"marker_{name}_{c}" for c in "xyz"), (False,) * 3)


@dataclass
class Block:
    """One block of a campaign, read and checked.

    Attributes
    ----------
    type : MeasureType
    index : int
        0-based position in the campaign's ``blocks`` list.
    spec : dict
        The block's fields as written (checked by the type).
    source : str
        Where its rows come from (the file, or the campaign for a ``distance``).
    Q : ndarray, shape ``(M, N)``
        Joint values (internal units); zeros for a block without joints.
    Y : ndarray, shape ``(M, y_width)``
        Observation data (0 where missing).
    weights : ndarray, shape ``(M, rows)``
        Row weights: ``1/sigma`` (times the rotation scale on rotation rows), 0 for a missing
        component.
    entities : list of tuple
        Keys of the campaign entities the block uses, in the order of ``nu``.
    sigma : float
        The block's stated (or campaign default) standard deviation, robot length unit.
    origin : str
        Where messages about the block point (``campaign file 'c.yaml', block 2 (plane)``); empty
        for a block read from a measurement CSV (its ``source`` then).
    """

    type: object
    index: int
    spec: dict
    source: str
    Q: np.ndarray
    Y: np.ndarray
    weights: np.ndarray
    entities: list = field(default_factory=list)
    sigma: float = 1.0
    origin: str = ""

    @property
    def n_obs(self) -> int:
        return len(self.Q)

    @property
    def rows(self) -> int:
        return self.weights.shape[1]

    @property
    def label(self) -> str:
        return f"block {self.index + 1} ({self.type.name})"


class MeasureType:
    """Base class of the measurement types (see the module docstring)."""

    name = ""
    needs_joints = True
    carries_length = False
    world_fixed = False
    fields = ()  # optional fields besides 'type', 'file', 'mapping', 'sigma', 'unit', 'missing', 'session'
    missing_allowed = False
    point_rows = False  # rows are points in the base frame, 3 per point (a world rotation turns them)
    has_rotation = False  # rotation rows (radians, weighted by the rotation scale) after 3 point rows: a pose
    tool_reading = False  # data = the tool point y[0:3] (and its rotation y[3:12]) in the measurement frame
    sees_orientation = False  # one observation sees the measurement frame's orientation (pose, markers)
    refers = None  # the field naming entities defined by blocks before it (a distance's 'between')
    why_rows = ""  # why a block needs min_rows rows (the message's tail)

    def check(self, spec: dict, at) -> dict:
        """The block's fields ``spec`` checked and normalized by the type (``at``: the block's
        location, ``at.fail(field, message)`` raises the one-line error)."""
        return spec

    def structure(self, spec) -> tuple:
        """Hashable key of what the residual expression depends on (the type and its shape)."""
        return (self.name,)

    def spec_of(self, key) -> dict:
        """A spec of structure ``key`` (placeholder names) to build the expression from."""
        return {"type": self.name}

    def rows(self, spec) -> int:
        raise NotImplementedError

    def y_width(self, spec) -> int:
        return 1  # a dummy value when the type reads no observation data

    def entities(self, spec) -> list[Entity]:
        return []

    def residual(self, T, nu, y, spec):
        raise NotImplementedError

    def start(self, block: Block, T0: np.ndarray, entity: Entity, value: np.ndarray | None) -> np.ndarray:
        """Start value of ``entity`` ``(k,)`` from this block's nominal end frames ``T0`` ``(M, 4, 4)``;
        ``value`` is a start another block gave (or None)."""
        return value if value is not None else np.zeros(entity.size)

    def min_rows(self, spec) -> int:
        return 1

    def read(self, reader, spec, checks, robot):
        """``(Q (M, N), Y (M, y_width), mask (M, rows))`` of the block (mask False: missing; ``Y``
        may hold NaN there: the campaign loader sets every non-finite cell to 0, weight 0)."""
        raise NotImplementedError
