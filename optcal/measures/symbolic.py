"""The symbolic (CasADi) model of a campaign problem, for the nlpsol back ends (``ipopt``, ``sqp``).

The same :class:`~optcal.problem.casadi_model.CasadiModel` a CSV problem gives them, built from
the types' own residual expressions (:func:`optcal.measures.evaluate.observation_function`, one
per block structure, mapped over the block's rows with the block's entries of ``z`` shared):

* ``x`` ``(n_x,)``: the variables, ``z = z_ref + P x`` (``P`` scatters them into the kept entries,
  ``z_ref`` the held entries' starts);
* ``par``: ``z_ref`` ``(n_full,)``, then per block ``vec(Q^T)`` ``(N M)``, ``vec(Y^T)`` ``(w M)``,
  ``vec(weights^T)`` ``(rows M)``, the roots of the robust weights ``(M)``, then the regularization
  diagonal ``sqrt(lam) S_x`` ``(n_x)``, then ``vec(C)`` column-major ``(k n_x)`` (the equality
  constraints ``g = C x`` of the constrained formulation, ``k = 0`` otherwise)
  (:meth:`~optcal.measures.problem.CampaignProblem.casadi_parameters`);
* ``r = [w_b,i * r_type(...)]`` block by block, then ``sqrt(lam) S_x x``; ``J = dr/dx`` by AD.

Models are cached by :meth:`structure_key` (the campaign's shape, not its data), whose first
element is :func:`campaign_casadi_model` itself: :func:`optcal.problem.casadi_model.build_casadi_model`
hands such a key to it.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..problem.casadi_model import CasadiModel
from .evaluate import observation_function, structure


def structure_key(problem) -> tuple:
    """Hashable shape of ``problem``'s symbolic model (the data are parameters)."""
    blocks = tuple((structure(b.spec), b.n_obs, b.rows, b.Y.shape[1], tuple(int(c) for c in cols),
                    lay.calibrates_base, lay.calibrates_tool, tuple(lay.columns))
                   for b, cols, lay in zip(problem.campaign.blocks, problem._cols, problem.block_layouts))
    return (campaign_casadi_model, problem.robot, problem.n_full, tuple(int(k) for k in problem.kept), blocks,
            int(problem.constraint_matrix.shape[0]))


def casadi_parameters(problem, robust_weights=None) -> np.ndarray:
    """Packed ``par`` of the model (module docstring) for ``problem``'s data."""
    sw = np.ones(problem.n_poses) if robust_weights is None else np.sqrt(np.asarray(robust_weights, float))
    parts = [problem.z_start]
    for b, o0 in zip(problem.campaign.blocks, problem._obs_start):
        parts += [b.Q.reshape(-1), b.Y.reshape(-1), b.weights.reshape(-1), sw[o0: o0 + b.n_obs]]
    reg = np.sqrt(problem.lam) * problem.regularization_scaling if problem.lam > 0 else np.zeros(problem.n_x)
    return np.concatenate(parts + [reg, problem.constraint_matrix.T.reshape(-1)])


def campaign_casadi_model(key) -> CasadiModel:
    """The :class:`CasadiModel` of a campaign :func:`structure_key` ``key``."""
    _, robot, n_full, kept, blocks, k_c = key
    n_x, n_q = len(kept), robot.n_joints
    x = ca.MX.sym("x", n_x)
    sizes = [n_full] + [s for _, m, rows, yw, *_ in blocks for s in (n_q * m, yw * m, rows * m, m)] + [n_x, k_c * n_x]
    par = ca.MX.sym("par", sum(sizes))
    parts, off = [], 0
    for size in sizes:
        parts.append(par[off:off + size])
        off += size
    P = np.zeros((n_full, n_x))
    P[list(kept), np.arange(n_x)] = 1.0
    held = np.ones(n_full)
    held[list(kept)] = 0.0
    z = ca.DM(held) * parts[0] + ca.mtimes(ca.DM(P), x)
    rs = []
    for k, (skey, m, rows, yw, cols, base, tool, columns) in enumerate(blocks):
        Q, Y, W, sw = parts[1 + 4 * k: 5 + 4 * k]
        fun = observation_function(robot, base, tool, columns, skey, len(cols) - len(columns), False)
        mapped = fun.map(f"obs_map_{k}", "serial", m, [0], [])
        r_raw = mapped(z[list(cols)], ca.reshape(Q, n_q, m), ca.reshape(Y, yw, m))  # (rows, m)
        rs.append(ca.vec(r_raw * ca.reshape(W, rows, m) * ca.repmat(ca.reshape(sw, 1, m), rows, 1)))
    n_data = sum(m * rows for _, m, rows, *_ in blocks)
    r = ca.vertcat(*rs, parts[-2] * x)
    g = ca.mtimes(ca.reshape(parts[-1], k_c, n_x), x) if k_c else ca.MX(0, 1)
    J = ca.jacobian(r, x)
    return CasadiModel(
        x=x, par=par, r=r, f=0.5 * ca.dot(r, r), g=g, J=J,
        residual_function=ca.Function("campaign_residual", [x, par], [r], ["x", "par"], ["r"]),
        jacobian_function=ca.Function("campaign_residual_jacobian", [x, par], [r, J], ["x", "par"], ["r", "J"]),
        n_data=n_data)
