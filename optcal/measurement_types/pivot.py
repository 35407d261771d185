"""``pivot``: every row is the tool point held at one unknown fixed point (a socket, a cone, a
sphere seat), ``r = p(q) - c`` (3 rows), ``c`` = ``point_<name>_x|y|z`` in the base frame.

Start: ``c`` = the mean of the nominal tool points of every row held at it. A block needs at
least 2 rows (one row only locates its point).
"""
from __future__ import annotations

import numpy as np

from ..kinematics import kinematics_for
from ..model.kinematic_params import kinematic_slices
from .base import MeasureType, point_entity


class PivotType(MeasureType):
    name = "pivot"
    fields = ("joints", "point")
    required = ("file", "point")
    point_rows = True
    why_rows = " (one row only locates its point)"

    def rows(self, spec) -> int:
        return 3

    def min_rows(self, spec) -> int:
        return 2

    def entities(self, spec):
        return [point_entity(str(spec["point"]))]

    def residual(self, T, nu, y, spec):
        return T[:3, 3] - nu[0:3]

    def start_parts(self, entity, parts):
        """Mean nominal tool point of the rows ``parts`` ``[(block, T0 (M, 4, 4)), ...]``, ``(3,)``."""
        return np.concatenate([T0[:, :3, 3] for _, T0 in parts]).mean(axis=0)

    def read(self, table, spec, robot):
        Q = table.joints(robot, spec.get("joints"))
        return Q, np.zeros((len(Q), 1)), np.ones((len(Q), 3), dtype=bool)


def pivot_tool_start(problem, z):
    """With the tool calibrated and pivot blocks of ``problem`` (a
    :class:`~optcal.measures.problem.CampaignProblem`): the classical pivot calibration, the tool
    point ``t`` and every pivot centre ``c_b`` from ``R_i t + p_i = c_b`` (flange frames
    ``R_i, p_i`` of the nominal robot, linear least squares, ``scipy.linalg.lstsq``), written
    into ``z`` (``tool_x|y|z`` errors and the points). Returns the tool point, or None when
    there is no such block or the rotations do not determine it (rank < 3 + 3 blocks)."""
    names = problem.layout.names
    if not all(f"tool_{c}" in names for c in "xyz"):
        return None
    blocks = [b for b, s in zip(problem.campaign.blocks, problem.sessions.of_block)
              if b.type.name == "pivot" and s == 0]  # the first session's tool (base_*, tool_*)
    points = list(dict.fromkeys(b.entities[0] for b in blocks))
    if not blocks:
        return None
    p_flange = problem.layout.expand(z[problem.sessions.columns[0]])  # the base at its start
    tool = kinematic_slices(problem.robot).tool
    p_flange[tool] = 0.0  # the tool frame at identity: T = flange frame
    kin = kinematics_for(problem.layout)
    rows, rhs = [], []
    for b in blocks:
        T = kin.fk(b.Q, p_flange)
        k = points.index(b.entities[0])
        for R, t in zip(T[:, :3, :3], T[:, :3, 3]):
            A = np.zeros((3, 3 + 3 * len(points)))
            A[:, :3] = R
            A[:, 3 + 3 * k: 6 + 3 * k] = -np.eye(3)
            rows.append(A)
            rhs.append(-t)
    A, y = np.vstack(rows), np.concatenate(rhs)
    import scipy.linalg  # 0.2 s of import: only for a closed-form frame start of a campaign

    sol, _, rank, sv = scipy.linalg.lstsq(A, y)
    if rank < A.shape[1] or sv[-1] <= 1e-6 * sv[0]:
        return None
    t0 = problem.layout.nominal_kinematic[tool][:3]
    for c, n in zip(sol[:3] - t0, "xyz"):
        z[names.index(f"tool_{n}")] = c
    for k, key in enumerate(points):
        z[problem.entity_columns[key]] = sol[3 + 3 * k: 6 + 3 * k]
    return sol[:3]
