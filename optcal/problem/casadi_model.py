"""The symbolic (CasADi) model of a calibration problem, for nlpsol-based solvers.

The model is **parametric in the data**, so one model (and any ``nlpsol`` built on it) serves
every problem of the same structure: same kinematics (robot, calibrated base/tool), measure,
variable columns, number of poses ``M`` and of equality constraints ``k``. Models are cached by
:attr:`optcal.problem.CalibrationProblem.structure_key`; nothing is built per iteration or per
trial.

Symbols (all ``casadi.MX``):

* ``x`` ``(n_x,)``: the variables (internal units, see :class:`CalibrationProblem`);
* ``par`` ``(n_par,)``: the data, packed by :meth:`CalibrationProblem.casadi_parameters`:
  ``vec(Q^T) (N*M)``, ``vec(Y^T) (ydim*M)``, whitening blocks ``W_i`` column-major
  ``(rows*rows*M)``, ``sqrt`` of the robust weights ``(M)``, regularization diagonal
  ``sqrt(lam) * S_x`` ``(n_x)``, ``vec(C)`` column-major ``(k*n_x)``.

Expressions:

* ``r`` ``(n_rows,)`` = ``[sqrt(w_i) W_i (f(q_i, p0 + E x) - y_i)]_i`` stacked pose by pose,
  then ``sqrt(lam) S_x x`` (all ``n_x`` regularization rows, zero when ``lam = 0``);
* ``f = 1/2 r^T r`` (the least-squares objective; the robust loss is handled by IRLS through
  the robust-weight parameters);
* ``g = C x`` ``(k,)``.

* ``J = dr/dx`` ``(n_rows, n_x)`` (explicit, from the per-pose SX AD Jacobian).

Functions: ``residual_function(x, par) -> r`` and ``jacobian_function(x, par) -> (r, J)``.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca

from ..kinematics import rows_per_pose
from ..measurement_types.registry import measure_type
from .backends import residual_jacobian_map


@dataclass(frozen=True, eq=False)
class CasadiModel:
    """Symbolic NLS model (see the module docstring).

    Attributes
    ----------
    x, par : casadi.MX
        Variables ``(n_x,)`` and packed data parameters ``(n_par,)``.
    r : casadi.MX
        Residual ``(n_rows,)``; rows ``[:n_data]`` data, then ``n_x`` regularization rows.
    f : casadi.MX
        ``1/2 r^T r``.
    g : casadi.MX
        ``C x``, ``(k,)`` (empty when there are no constraints).
    J : casadi.MX
        ``dr/dx`` ``(n_rows, n_x)`` (explicit; use ``J.T @ J`` as Gauss-Newton Hessian).
    residual_function, jacobian_function : casadi.Function
        ``(x, par) -> r`` and ``(x, par) -> (r, J)``.
    n_data : int
        Number of data rows ``M * rows``.
    """

    x: object
    par: object
    r: object
    f: object
    g: object
    J: object
    residual_function: object
    jacobian_function: object
    n_data: int

    def nlp(self) -> dict:
        """The ``{'x', 'p', 'f', 'g'}`` dict for ``casadi.nlpsol``."""
        return {"x": self.x, "p": self.par, "f": self.f, "g": self.g}


@lru_cache(maxsize=32)
def build_casadi_model(structure_key) -> CasadiModel:
    """Build (once per structure) the model of :class:`CasadiModel`.

    Parameters
    ----------
    structure_key : tuple
        ``(robot, base, tool, measure, kin_columns, n_poses, n_constraints)`` as given by
        :attr:`CalibrationProblem.structure_key`; a key whose first element is callable is
        built by it (a campaign's, :mod:`optcal.measures.symbolic`).

    Notes
    -----
    The data rows and their Jacobian come from the per-structure SX map
    :func:`optcal.problem.backends.residual_jacobian_map` (AD with respect to ``x`` only), then
    are whitened pose by pose; ``J`` is that explicit Jacobian (not re-derived through MX).
    """
    if callable(structure_key[0]):
        return structure_key[0](structure_key)
    robot, base, tool, measure, columns, m, k = structure_key
    fun = residual_jacobian_map(robot, base, tool, measure, columns, m)
    n_x = len(columns)
    rows = rows_per_pose(measure)
    ydim = measure_type(measure).y_width({})
    n_q = robot.n_joints
    sizes = [n_q * m, ydim * m, rows * rows * m, m, n_x, k * n_x]
    x = ca.MX.sym("x", n_x)
    par = ca.MX.sym("par", sum(sizes))
    parts, off = [], 0
    for size in sizes:
        parts.append(par[off:off + size])
        off += size
    Q = ca.reshape(parts[0], n_q, m)
    Y = ca.reshape(parts[1], ydim, m)
    Wb = ca.reshape(parts[2], rows * rows, m)
    sw = ca.reshape(parts[3], 1, m)
    reg = parts[4]
    r_raw, J_raw = fun(x, Q, Y)  # (rows, m), (rows, m * n_x)
    w = ca.SX.sym("W", rows * rows)
    rr = ca.SX.sym("r", rows)
    jj = ca.SX.sym("J", rows, n_x)
    s = ca.SX.sym("s")
    Wm = s * ca.reshape(w, rows, rows)
    whiten = ca.Function("whiten", [w, rr, s, jj], [ca.mtimes(Wm, rr), ca.mtimes(Wm, jj)])
    r_w, J_w = whiten.map(m)(Wb, r_raw, sw, J_raw)
    r = ca.vertcat(ca.vec(r_w), reg * x)
    J = ca.vertcat(*ca.horzsplit(J_w, n_x), ca.diag(reg))
    g = ca.mtimes(ca.reshape(parts[5], k, n_x), x) if k else ca.MX(0, 1)
    return CasadiModel(
        x=x, par=par, r=r, f=0.5 * ca.dot(r, r), g=g, J=J,
        residual_function=ca.Function("calibration_residual", [x, par], [r], ["x", "par"], ["r"]),
        jacobian_function=ca.Function("calibration_residual_jacobian", [x, par], [r, J], ["x", "par"],
                                      ["r", "J"]),
        n_data=rows * m)
