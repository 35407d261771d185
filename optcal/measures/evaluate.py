"""A block's residual and AD Jacobian over its rows, on the blockwise generated-C path.

The type's one residual expression ``r(T(q, p), nu, y)`` (:mod:`optcal.measurement_types.base`) is composed
with the robot's symbolic forward kinematics at ``p = p0 + E x`` (``E`` selects the layout's
kinematic-vector ``columns``) and differentiated by CasADi with respect to ``(x, nu)`` only (the
whole-rows evaluation: only the entries that are variables, :meth:`BlockEvaluator.kept`).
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

import copy
from functools import lru_cache

import casadi as ca
import numpy as np

from ..kinematics.blockmap import SmallCall, block_call, default_engine
from ..kinematics.hoist import hoisted, joint_features
from ..kinematics.symbolic import symbolic_fk
from ..model.layout import kinematic_vector
from ..measurement_types.registry import measure_type
from ..problem.reduction import normal_reduction


def structure(spec) -> tuple:
    """Hashable key of what a block's residual expression depends on (type and shape: the type's
    :meth:`~optcal.measurement_types.base.MeasureType.structure`)."""
    return measure_type(spec["type"]).structure(spec)


@lru_cache(maxsize=128)
def observation_function(robot, base: bool, tool: bool, columns: tuple, key: tuple, n_nu: int,
                         jacobian: bool = True, wrt: tuple | None = None):
    """Per-observation CasADi Function of a block structure ``key`` (see the module docstring);
    its Jacobian with respect to the entries ``wrt`` of ``w`` only (default all)."""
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
        outs.append(ca.densify(ca.jacobian(r, w if wrt is None else ca.vertcat(*[w[i] for i in wrt])).T))
        names.append("J_T")
    tag = f"obs_{key[0]}{'_jac' if jacobian else ''}"
    return ca.Function(tag, [w, q, y], outs, ["x", "q", "y"], names, {"cse": True})


@lru_cache(maxsize=128)
def hoisted_observation_function(*key):
    """:func:`observation_function` without its pose-independent work, or None (cached)."""
    return hoisted(observation_function(*key))


class BlockEvaluator:
    """Raw residual ``(M, rows)`` and Jacobian ``(M, rows, n_J)`` of one block (``n_J = n_k + n_nu``,
    or the entries :meth:`kept` names).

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
        self.wrt = None  # the Jacobian's columns (entries of [x; nu]); None: all
        self.n_J = None

    def bind(self, n_nu: int, wrt: tuple | None = None, jacobians=(True, False)):
        """Build (or load) the block's kernels, with and without the Jacobian (``jacobians``),
        the Jacobian with respect to the entries ``wrt`` of ``[x; nu]`` only (default all)."""
        self.n_nu, self.wrt = n_nu, wrt
        self.n_J = n_nu + self.n_k if wrt is None else len(wrt)
        qcs = None
        for jac in jacobians:
            fkey = (*self._key, n_nu, jac) + ((wrt,) if jac and wrt is not None else ())
            h = hoisted_observation_function(*fkey) if self.block.type.needs_joints else None
            if h is None:
                call = block_call(observation_function(*fkey), shared=(0,), engine=self._engine)
                self._bound[jac] = (call.bind(self.m, {1: self.block.Q, 2: self.block.Y}), None)
            else:
                qcs = joint_features(self.block.Q) if qcs is None else qcs
                bound = block_call(h.g, shared=(0,), engine=self._engine).bind(self.m, {1: qcs, 2: self.block.Y})
                self._bound[jac] = (bound, SmallCall(h.pre, out=bound.shared[0]))  # pre(x) is g's input
        return self

    def kept(self, wrt) -> "BlockEvaluator":
        """This evaluator with its Jacobian on the entries ``wrt`` of ``[x; nu]`` only (the
        variables: no derivative computed for held entries); ``self`` when ``wrt`` is all of them."""
        wrt = tuple(int(i) for i in wrt)
        if wrt == tuple(range(self.n_k + self.n_nu)):
            return self
        out = copy.copy(self)
        out._bound = {False: self._bound[False]}
        return out.bind(self.n_nu, wrt, jacobians=(True,))

    def _shared(self, w, jacobian):
        bound, pre = self._bound[jacobian]
        return bound, {0: w if pre is None else pre(w)}

    def each(self, w, jacobian: bool = True):
        """Yield ``(start, stop, r (n, rows), J (n, rows, n_J) or None)`` per block of rows at
        ``w = [x; nu]`` (views of the evaluation buffers, valid until the next block: no copies)."""
        bound, shared = self._shared(w, jacobian)
        for a, b, outs in bound.blocks(shared):
            r = outs[0].reshape(b - a, self.rows)
            yield a, b, r, (outs[1].reshape(b - a, self.rows, self.n_J) if jacobian else None)

    def residual(self, w) -> np.ndarray:
        """Raw residual ``(M, rows)`` at ``w = [x; nu]``."""
        bound, shared = self._shared(w, False)
        (r,) = bound(shared)
        return r.reshape(self.m, self.rows)

    def residual_and_jacobian(self, w):
        """Raw residual ``(M, rows)`` and Jacobian ``(M, rows, n_J)`` at ``w = [x; nu]``."""
        bound, shared = self._shared(w, True)
        r, J = bound(shared)
        return r.reshape(self.m, self.rows), J.reshape(self.m, self.rows, self.n_J)

    def rows_at(self, w):
        """``(r (M, rows), J (M, rows, n_J))`` at ``w = [x; nu]``: views of the evaluation
        buffers, valid until this evaluator's next evaluation (no copies)."""
        bound, pre = self._bound[True]
        if pre is not None:
            pre(w)  # written into the bound shared input
        r, J = bound.views(None if pre is not None else {0: w})
        return r.reshape(self.m, self.rows), J.reshape(self.m, self.rows, self.n_J)


REMEMBERED = {True: 2, False: 1}
"""Evaluations :class:`StackedRows` remembers, with and without the Jacobian: the current iterate
and the trial step (a rejected last trial leaves the solution's rows remembered)."""
STACK_ROWS = 8192
"""Campaigns of at most this many data rows are evaluated whole by :class:`StackedRows` (one
``(n_data, n_x)`` Jacobian, remembered); larger ones stream in evaluation blocks."""


class StackedRows:
    """The whitened residual ``(n_data,)`` and Jacobian ``(n_data, n_x)`` of all blocks, whole.

    One pass over the blocks' bound evaluators: each campaign block's raw rows are kept and
    weighted, and its Jacobian, computed for the block's variables only
    (:meth:`BlockEvaluator.kept`), is weighted into a contiguous ``(rows, variables of the
    block)`` array.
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
            ev = ev.kept(sel)  # the Jacobian of the variables only
            sel = None if ev.wrt is not None or np.array_equal(sel, np.arange(ev.n_J)) else sel
            self._parts.append((a0, ev, np.asarray(cols, dtype=int), sel, uniform, w.reshape(-1, 1), _runs(dst)))
            a0 += rows
        self.n_data = a0
        self._dst = [np.asarray(dst, dtype=int) for _, dst in x_columns]
        self._into = [(d[:, None] * self.n_x + d[None, :]).reshape(-1) for d in self._dst]  # G's flat entries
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
        for a0, ev, cols, sel, uniform, w, _ in self._parts:
            a1 = a0 + ev.m * ev.rows
            if jacobian:  # all rows at once (read in place), weighted into a new array
                rb, Jb = ev.rows_at(z[cols])
                Jb = Jb.reshape(a1 - a0, -1) if sel is None else np.take(Jb.reshape(a1 - a0, -1), sel, axis=1)
                Jp = np.multiply(Jb, uniform if uniform is not None else w)
                Jp.flags.writeable = False
                parts.append(Jp)
            else:
                rb = ev.residual(z[cols])
            raw[a0:a1] = rb.reshape(-1)
            np.multiply(raw[a0:a1, None], uniform if uniform is not None else w, out=r[a0:a1, None])
        r.flags.writeable = raw.flags.writeable = False
        hit = {"z": key, "r": r, "raw": raw, "parts": parts if jacobian else None, "J": None}
        self._memo[jacobian] = [hit] + self._memo[jacobian][: REMEMBERED[jacobian] - 1]
        return hit

    def normal_equations(self, z):
        """``(J^T J (n_x, n_x), J^T r (n_x,), r^T r)`` at ``z``: one BLAS product per campaign
        block on its own variables, added into their rows and columns (remembered with the
        evaluation at ``z``; read-only)."""
        hit = self._evaluate(z, True)
        if "normal" not in hit:
            r = hit["r"]
            G, g, grams = np.zeros((self.n_x, self.n_x)), np.zeros(self.n_x), []
            flat = G.reshape(-1)
            for (a0, *_, runs), Jp, dst, into in zip(self._parts, hit["parts"], self._dst, self._into):
                Gp, gp = Jp.T @ Jp, Jp.T @ r[a0: a0 + len(Jp)]
                grams.append(Gp)
                if len(runs) == 1:  # one range of x: slices
                    G[runs[0][1], runs[0][1]] += Gp
                    g[runs[0][1]] += gp
                else:  # each entry of G once: a scatter
                    flat[into] += Gp.reshape(-1)
                    g[dst] += gp
            G.flags.writeable = g.flags.writeable = False
            hit["normal"], hit["grams"] = (G, g, float(r @ r)), grams
        return hit["normal"]

    def reduction(self, z):
        """The :class:`~optcal.problem.reduction.Reduction` of the rows at ``z`` from
        :meth:`normal_equations` (:func:`~optcal.problem.reduction.normal_reduction`), None when
        ``J^T J`` is not well conditioned; remembered with the evaluation (the solver's last
        factor is the covariance's)."""
        hit = self._evaluate(z, True)
        if "reduction" not in hit:
            hit["reduction"] = normal_reduction(*self.normal_equations(z))
        return hit["reduction"]

    def block_grams(self, z) -> list:
        """``[(variables (k_b,), J_b^T J_b (k_b, k_b))]``: every campaign block's Gram on its own
        variables (their indices in ``x``) at ``z``, the products of :meth:`normal_equations`."""
        self.normal_equations(z)
        return list(zip(self._dst, self._evaluate(z, True)["grams"]))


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
