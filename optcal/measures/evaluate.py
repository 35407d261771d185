"""A block's residual and AD Jacobian over its rows, on the blockwise generated-C path.

The type's one residual expression ``r(T(q, p), nu, y)`` (:mod:`optcal.measurement_types.base`) is composed
with the robot's symbolic forward kinematics at ``p = p0 + E x`` (``E`` selects the layout's
kinematic-vector ``columns``) and differentiated by CasADi with respect to ``(x, nu)`` only.
The per-observation Function ``(w = [x; nu] (n_k + n_nu,), q (N,), y (w,)) -> (r (rows,),
[dr/dx, dr/dnu]^T (n_k + n_nu, rows))`` is cached per structure, rewritten without its
pose-independent work when it can be (:func:`optcal.kinematics.hoist.hoisted`: cosines of the
joint angles by angle addition from ``cos q``, ``sin q`` computed once per data set, the parts
that depend on ``w`` alone evaluated once per evaluation) and mapped over fixed-size blocks of
rows by :mod:`optcal.kinematics.blockmap` (``w`` shared; the transposed Jacobian makes the mapped
output the C-order ``(M * rows, n_k + n_nu)`` stack itself). Nothing is built per call or per
iteration; with a C compiler each map is generated C, compiled once.
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from ..kinematics.blockmap import SmallCall, block_call, default_engine
from ..kinematics.hoist import hoisted, joint_features
from ..kinematics.symbolic import symbolic_fk
from ..model.layout import kinematic_vector
from ..measurement_types.registry import measure_type


def structure(spec) -> tuple:
    """Hashable key of what a block's residual expression depends on (type and shape: the type's
    :meth:`~optcal.measurement_types.base.MeasureType.structure`)."""
    return measure_type(spec["type"]).structure(spec)


@lru_cache(maxsize=128)
def observation_function(robot, base: bool, tool: bool, columns: tuple, key: tuple, n_nu: int,
                         jacobian: bool = True):
    """Per-observation CasADi Function of a block structure ``key`` (see the module docstring)."""
    mt = measure_type(key[0])
    spec = mt.spec_of(key)
    n_x = len(columns)
    w = ca.SX.sym("w", n_x + n_nu)
    x, nu = w[:n_x], w[n_x:]
    q = ca.SX.sym("q", robot.n_joints)
    y = ca.SX.sym("y", mt.y_width(spec))
    p0 = kinematic_vector(robot)
    E = np.zeros((len(p0), n_x))
    E[list(columns), np.arange(n_x)] = 1.0
    p = ca.DM(p0) + ca.mtimes(ca.DM(E), x)
    T = symbolic_fk(robot, q, p, base=base, tool=tool) if mt.needs_joints else ca.SX.eye(4)
    r = ca.densify(mt.residual(T, nu, y, spec))
    outs, names = [r], ["r"]
    if jacobian:
        outs.append(ca.densify(ca.jacobian(r, w).T))
        names.append("J_T")
    tag = f"obs_{key[0]}{'_jac' if jacobian else ''}"
    return ca.Function(tag, [w, q, y], outs, ["x", "q", "y"], names, {"cse": True})


@lru_cache(maxsize=128)
def hoisted_observation_function(*key):
    """:func:`observation_function` without its pose-independent work, or None (cached)."""
    return hoisted(observation_function(*key))


class BlockEvaluator:
    """Raw residual ``(M, rows)`` and Jacobian ``(M, rows, n_k + n_nu)`` of one block.

    Parameters
    ----------
    layout : ParameterLayout
    block : Block
    engine : {'c', 'vm'}, optional
        Default :func:`optcal.kinematics.blockmap.default_engine`.
    """

    def __init__(self, layout, block, engine: str | None = None):
        self.block = block
        self.m, self.rows = block.n_obs, block.rows
        self.n_nu = None
        engine = default_engine() if engine is None else engine
        self._key = (layout.robot, layout.calibrates_base, layout.calibrates_tool, tuple(layout.columns),
                     structure(block.spec))
        self.n_k = layout.n
        self._bound = {}
        self._engine = engine

    def bind(self, n_nu: int):
        self.n_nu = n_nu
        qcs = None
        for jac in (True, False):
            h = hoisted_observation_function(*self._key, n_nu, jac) if self.block.type.needs_joints else None
            if h is None:
                call = block_call(observation_function(*self._key, n_nu, jac), shared=(0,), engine=self._engine)
                self._bound[jac] = (call.bind(self.m, {1: self.block.Q, 2: self.block.Y}), None)
            else:
                qcs = joint_features(self.block.Q) if qcs is None else qcs
                call = block_call(h.g, shared=(0,), engine=self._engine)
                self._bound[jac] = (call.bind(self.m, {1: qcs, 2: self.block.Y}), SmallCall(h.pre))
        return self

    def _shared(self, x, nu, jacobian):
        bound, pre = self._bound[jacobian]
        w = np.concatenate([x, nu])
        return bound, {0: w if pre is None else pre(w)}

    def each(self, x, nu, jacobian: bool = True):
        """Yield ``(start, stop, r (n, rows), J (n, rows, n_k + n_nu) or None)`` per block of rows
        (views of the evaluation buffers, valid until the next block: no copies)."""
        bound, shared = self._shared(x, nu, jacobian)
        for a, b, outs in bound.blocks(shared):
            r = outs[0].reshape(b - a, self.rows)
            yield a, b, r, (outs[1].reshape(b - a, self.rows, self.n_k + self.n_nu) if jacobian else None)

    def residual(self, x, nu) -> np.ndarray:
        bound, shared = self._shared(x, nu, False)
        (r,) = bound(shared)
        return r.reshape(self.m, self.rows)

    def residual_and_jacobian(self, x, nu):
        bound, shared = self._shared(x, nu, True)
        r, J = bound(shared)
        return r.reshape(self.m, self.rows), J.reshape(self.m, self.rows, self.n_k + self.n_nu)


REMEMBERED = {True: 2, False: 1}
"""Evaluations :class:`StackedRows` remembers, with and without the Jacobian: the current iterate
and the trial step (a rejected last trial leaves the solution's rows remembered)."""
STACK_ROWS = 8192
"""Campaigns of at most this many data rows are evaluated whole by :class:`StackedRows` (one
``(n_data, n_x)`` Jacobian, remembered); larger ones stream in evaluation blocks."""


class StackedRows:
    """The whitened residual ``(n_data,)`` and Jacobian ``(n_data, n_x)`` of all blocks, whole.

    One pass over the blocks' bound evaluators: each campaign block's raw rows are kept and
    weighted, and the columns of its Jacobian that are variables are gathered (one ``take``) into
    a contiguous ``(rows, variables of the block)`` array, weighted in place.
    The normal equations are then one BLAS product per campaign block, added into its variables'
    rows and columns; the stacked ``(n_data, n_x)`` Jacobian is written only when asked for. The
    last evaluations are remembered by the full parameter vector ``z`` (the solver's start, its last
    accepted iterate, the result's cost, statistics and covariance at the solution read the same
    rows: one evaluation; the two last with the Jacobian, :data:`REMEMBERED`); the arrays returned
    are read-only.

    Parameters
    ----------
    blocks : list of Block
    evaluators : list of BlockEvaluator
        Bound, one per block.
    columns : list of ndarray
        Per block: the entries of ``z`` its evaluator reads (its frame columns, then its nuisance).
    x_columns : list of (ndarray, ndarray)
        Per block: its local columns that are variables and their index in ``x``.
    n_x : int
        Number of variables.
    """

    def __init__(self, blocks, evaluators, columns, x_columns, n_x: int):
        self.n_x = int(n_x)
        self._parts, a0 = [], 0
        for b, ev, cols, (sel, dst) in zip(blocks, evaluators, columns, x_columns):
            rows = b.n_obs * b.rows
            w = np.asarray(b.weights, dtype=float).reshape(-1)
            uniform = float(w[0]) if w.size and np.all(w == w[0]) else None
            sel, dst = np.asarray(sel, dtype=int), np.asarray(dst, dtype=int)
            self._parts.append((a0, ev, cols[: ev.n_k], cols[ev.n_k:], sel, uniform, w.reshape(-1, 1), _runs(dst)))
            a0 += rows
        self.n_data = a0
        self.spans = [(p[0], p[0] + b.n_obs * b.rows) for p, b in zip(self._parts, blocks)]
        self.forget()

    def forget(self) -> None:
        """Drop the remembered evaluations (the next call evaluates)."""
        self._memo = {True: [], False: []}

    def __call__(self, z, jacobian: bool = True):
        """``(r (n_data,), J (n_data, n_x) or None)`` at the full parameter vector ``z``."""
        hit = self._evaluate(z, jacobian)
        if not jacobian:
            return hit["r"], None
        if hit["J"] is None:
            J = np.zeros((self.n_data, self.n_x))
            for (a0, *_, runs), Jp in zip(self._parts, hit["parts"]):
                for src, dst in runs:  # the block's variables: a few contiguous ranges of x
                    J[a0: a0 + len(Jp), dst] = Jp[:, src]
            J.flags.writeable = False
            hit["J"] = J
        return hit["r"], hit["J"]

    def raw(self, z) -> np.ndarray:
        """The unweighted rows ``(n_data,)`` at ``z`` (remembered ones when at ``z``)."""
        return self._evaluate(z, False)["raw"]

    def _evaluate(self, z, jacobian: bool) -> dict:
        key = np.asarray(z, dtype=float).tobytes()  # bytes: a cheaper test than np.array_equal
        for jac in ((True, False) if not jacobian else (True,)):
            for hit in self._memo[jac]:
                if hit["z"] == key:
                    return hit
        r, raw = np.empty(self.n_data), np.empty(self.n_data)
        parts = []
        for a0, ev, dcols, ncols, sel, uniform, w, _ in self._parts:
            a1 = a0 + ev.m * ev.rows
            if jacobian:  # all rows at once (the evaluation blocks copied out), then one gather
                rb, Jb = ev.residual_and_jacobian(z[dcols], z[ncols])
                Jp = np.take(Jb.reshape(a1 - a0, -1), sel, axis=1)
                Jp *= uniform if uniform is not None else w
                Jp.flags.writeable = False
                parts.append(Jp)
            else:
                rb = ev.residual(z[dcols], z[ncols])
            raw[a0:a1] = rb.reshape(-1)
            np.multiply(raw[a0:a1, None], uniform if uniform is not None else w, out=r[a0:a1, None])
        r.flags.writeable = raw.flags.writeable = False
        hit = {"z": key, "r": r, "raw": raw, "parts": parts if jacobian else None, "J": None}
        self._memo[jacobian] = [hit] + self._memo[jacobian][: REMEMBERED[jacobian] - 1]
        return hit

    def normal_equations(self, z):
        """``(J^T J (n_x, n_x), J^T r (n_x,), r^T r)`` at ``z``: one BLAS product per campaign
        block on its own variables, added into their rows and columns (the remembered rows when
        ``z`` is a remembered evaluation's)."""
        hit = self._evaluate(z, True)
        r = hit["r"]
        G, g = np.zeros((self.n_x, self.n_x)), np.zeros(self.n_x)
        for (a0, *_, runs), Jp in zip(self._parts, hit["parts"]):
            Gp, gp = Jp.T @ Jp, Jp.T @ r[a0: a0 + len(Jp)]
            for s1, d1 in runs:  # slices: no gather/scatter of G
                g[d1] += gp[s1]
                for s2, d2 in runs:
                    G[d1, d2] += Gp[s1, s2]
        return G, g, float(r @ r)


def _runs(dst) -> list:
    """``[(source slice, destination slice)]`` covering ``arange(len(dst)) -> dst`` by runs where
    ``dst`` advances by one (a block's variables are a few contiguous ranges of ``x``)."""
    dst = np.asarray(dst, dtype=int)
    cut = np.flatnonzero(np.diff(dst) != 1) + 1
    out, s = [], 0
    for d in np.split(dst, cut):
        if len(d):
            out.append((slice(s, s + len(d)), slice(int(d[0]), int(d[-1]) + 1)))
            s += len(d)
    return out
