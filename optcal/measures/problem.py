"""The campaign problem: robot errors, frames and every block's nuisance in one vector.

Variables (paper eq. 35, 36 as a nonlinear model over several measurement types)::

    z = [dp (n,) | nu (n_nu,)]        dp: the layout's robot and frame errors, nu: nuisance blocks
    r_b,i = w_b,i * r_type(T(q_i, p0 + E dp), nu_b, y_i)          block b, observation i
    min 1/2 sum ||r_b,i||^2

``nu`` is the concatenation of the campaign's entities (fixed points, planes, marker offsets) in
first-use order, ``nu_b`` the entities block ``b`` names; ``w_b,i`` ``(rows,)`` is ``1/sigma_b``
(0 for a missing reading). The parameter vector is thus named blocks: the layout's (joint
errors, ``base_*``, ``tool_*``) then the nuisance (``point_<p>_x|y|z``,
``plane_<p>_tilt_u|tilt_v|offset``, ``marker_<m>_x|y|z``), then, with several measurement
sessions, each further session's frames (``session_<s>_base_*``, ``session_<s>_tool_*``:
:mod:`optcal.measures.sessions`, whose blocks read them in place of the layout's frame
entries); :attr:`names` lists them. Every session's frames start in closed form on its own
position and pose rows, the entities from the nominal robot in those frames.

The solver's variables ``x`` ``(n_x,)`` are the kept (identifiable) entries of ``z``
(formulation ``reduced``, the default): ``z = z_ref`` with ``z[kept] = x``, the dropped entries held
at their start (robot errors at 0, i.e. nominal) so that the gauges the campaign cannot see
(:mod:`optcal.measures.gauges`) are fixed. Formulation ``full`` keeps every entry (minimum-norm
steps of the solvers handle the null space). ``regularized`` and ``bounded`` keep every robot
error (the prior or the bounds act on them, as for CSV data) and the identifiable frame and
nuisance entries: a gauge that moves only frames and nuisance (which are never regularized nor
bounded by default) stays held at its start. ``constrained`` keeps every one of the robot's own
errors (not its frames) and the identifiable frame and nuisance entries, with ``C x = 0``
(:attr:`constraint_matrix` ``(k, n_x)``, :attr:`nullspace`): by default one row per robot error
the gauges leave free (held at 0 = nominal: the ``reduced`` solution); or the formulation's
``constraints`` ``(k, n)`` over the layout's entries (as for CSV data; a frame entry a row names
is a variable too). A frame or nuisance entry a gauge leaves free stays held at its start (which
is not 0, so no homogeneous constraint can hold it there).

The interface is the one :class:`~optcal.problem.CalibrationProblem` offers the solvers
(``x0``, ``residual_and_jacobian``, ``reduced_residual_and_jacobian``, ``data_blocks``,
``cost``, ``robust_weights``, ``column_scales``, bounds and constraints, ...), so the
least-squares back ends (``levenberg-marquardt``, ``gauss-newton``, ``paper``) run it unchanged.
"""
from __future__ import annotations

import numpy as np

from .. import linalg
from ..errors import ProblemError
from ..kinematics import kinematics_for
from ..problem.formulation import Formulation
from ..problem.formulation_terms import LeastSquaresRows, bounds, equality_constraints, regularization_scaling
from ..problem.lambda_choice import choose_lambda
from ..problem.reduction import reduce
from ..problem.robust import irls_weights, robust_cost
from ..problem.casadi_model import build_casadi_model
from ..measurement_types.pivot import pivot_tool_start
from . import symbolic
from .evaluate import STACK_ROWS, BlockEvaluator, StackedRows
from .gauges import campaign_gauges
from .joint_sides import side_layout
from .sessions import plan_sessions, start_frames


KINDS = ("reduced", "full", "constrained", "regularized", "bounded")
"""Formulations a campaign takes (every kind of :mod:`optcal.problem.formulation`)."""


class _Rank:
    """What the solvers read of an analysis: the rank of the variables (all kept ones)."""

    def __init__(self, rank):
        self.rank = rank


class CampaignProblem(LeastSquaresRows):
    """A campaign calibration problem (see the module docstring).

    Parameters
    ----------
    layout : ParameterLayout
        Robot (and base/tool frame) errors under study, ``(n,)``.
    campaign : Campaign
    formulation : Formulation or {'reduced', 'full', 'constrained', 'regularized', 'bounded'}
        As for CSV data (:mod:`optcal.problem.formulation`): ``regularized`` pulls the robot's own
        errors towards 0 (nominal), ``bounded`` bounds them; the frames and every nuisance entry
        are free (:mod:`optcal.model.parameter_blocks`). A robust ``loss`` reweights whole
        observations (one IRLS weight per row of a block's file).
    engine : {'c', 'vm'}, optional
    rtol : float
        Relative singular-value tolerance of the gauge analysis.
    hold_robot : bool
        Only the nuisance entries are variables (the robot and its frames held at the layout's
        robot): validation of a calibrated robot on another campaign (may have ``n_x = 0``).
    """

    def __init__(self, layout, campaign, formulation="reduced", *, engine=None, rtol: float = 1e-9,
                 hold_robot: bool = False):
        formulation = Formulation(formulation) if isinstance(formulation, str) else formulation
        if formulation.kind not in KINDS:
            raise ProblemError(f"campaign formulation {formulation.kind!r}: expected one of {', '.join(KINDS)}")
        self.layout, self.campaign = layout, campaign
        self.formulation = formulation
        self.robot = layout.robot
        ents = list(campaign.entities.values())
        self.nuisance_names = tuple(n for e in ents for n in e.names)
        offsets, k = {}, layout.n
        for e in ents:
            offsets[e.key] = np.arange(k, k + e.size)
            k += e.size
        self.entity_columns = offsets
        self.sessions = plan_sessions(layout, campaign, k)
        self.parameter_blocks = layout.with_blocks(
            [(f"{e.kind} {e.name}", e.names, e.angle, (False,) * e.size) for e in ents]
            + [(f"session {n[len('session_'):].rsplit('_', 2)[0]}", (n,), (a,), (a,))
               for n, a in zip(self.sessions.extra_names, self.sessions.extra_angle)])
        self.names = self.parameter_blocks.names
        self.n_full = len(self.names)
        self.full_column_scales = self.parameter_blocks.column_scales()  # as a CSV problem's (joint terms: 1/L)
        self._p0 = layout.nominal_kinematic
        self.z_start = self._start()
        self._evals, self._cols, self.block_layouts = [], [], []
        for b, s in zip(campaign.blocks, self.sessions.of_block):
            nu_idx = np.concatenate([offsets[key] for key in b.entities]) if b.entities else np.zeros(0, int)
            lay, keep = side_layout(layout, self.sessions.sides[s])  # link side: no compliance columns
            self._evals.append(BlockEvaluator(lay, b, engine).bind(len(nu_idx)))
            self.block_layouts.append(lay)
            self._cols.append(np.concatenate([self.sessions.columns[s][keep], nu_idx]).astype(int))
        self.block_rows = [b.n_obs * b.rows for b in campaign.blocks]
        self.n_data = int(sum(self.block_rows))
        self.n_poses = sum(b.n_obs for b in campaign.blocks)
        self.rtol = float(rtol)
        self.gauges = campaign_gauges(self, self._z_analysis, rtol=rtol)
        kept, C = self._variables(formulation)
        self.kept = kept[kept >= layout.n] if hold_robot else kept
        C = C[:0] if hold_robot else C  # the robot held: nothing to constrain
        self.n_x = len(self.kept)
        if self.n_x == 0 and not hold_robot:
            raise ProblemError(f"{campaign.path}: the campaign determines nothing "
                               f"({'; '.join(g.words for g in self.gauges.named) or 'no data'})")
        self.column_scales = self.full_column_scales[self.kept]
        pos = np.full(self.n_full, -1)
        pos[self.kept] = np.arange(self.n_x)
        self._x_cols = []  # per block: (its local columns that are variables, their index in x)
        for cols in self._cols:
            sel = np.flatnonzero(pos[cols] >= 0)
            self._x_cols.append((sel, pos[cols][sel]))
        self._row_start = np.concatenate([[0], np.cumsum(self.block_rows)]).astype(int)
        self._obs_start = np.concatenate([[0], np.cumsum([b.n_obs for b in campaign.blocks])]).astype(int)
        self._stack = (StackedRows(campaign.blocks, self._evals, self._cols, self._x_cols, self.n_x)
                       if self.n_data <= STACK_ROWS else None)  # small campaigns: whole rows, remembered
        self.variable_names = tuple(self.names[k] for k in self.kept)
        self.variable_layout = vl = self.parameter_blocks.take(self.kept)
        self.lower, self.upper = bounds(formulation, vl)
        self.constraint_matrix = np.zeros((len(C), self.n_x))  # C on the variables
        self.constraint_matrix[:, self.kept < layout.n] = C[:, self.kept[self.kept < layout.n]]
        self.nullspace = linalg.null_space(self.constraint_matrix) if self.has_constraints else np.eye(self.n_x)
        self.regularization_scaling = regularization_scaling(formulation, vl)
        self.analysis = _Rank(self.n_x)
        self.measure = "campaign"
        self.lam, self.lam_method, self.lambda_choice = 0.0, formulation.lambda_method, None
        self.n_rows = self.n_data
        if self.lam_method is not None:  # GCV / L-curve on the data rows at the start (lam = 0)
            self.lambda_choice = choose_lambda(self, self.lam_method)
            self.lam = float(self.lambda_choice)
        elif formulation.lam is not None:
            self.lam = float(formulation.lam)
        self.n_rows = self.n_data + (self.n_x if self.lam > 0 else 0)

    def _variables(self, formulation):
        """The kept entries of ``z`` ``(n_x,)`` and the equality constraints over the layout's entries
        ``C`` ``(k, n)`` (module docstring; ``(0, n)`` but for ``constrained``)."""
        kind, n, g_kept = formulation.kind, self.layout.n, self.gauges.kept
        if kind == "reduced":
            return np.asarray(g_kept, dtype=int), np.zeros((0, n))
        if kind == "full":
            return np.arange(self.n_full), np.zeros((0, n))
        if kind in ("regularized", "bounded"):  # every robot error; the frames and nuisance a gauge
            return np.union1d(np.arange(n), g_kept).astype(int), np.zeros((0, n))  # leaves free stay held
        own = np.flatnonzero(~self.layout.frame_mask)  # the robot's own errors (not its frames)
        C = equality_constraints(formulation, n, lambda: np.setdiff1d(own, g_kept))
        named = np.flatnonzero(np.any(C != 0, axis=0))  # a frame entry a user constraint names
        return np.union1d(np.union1d(own, g_kept), named).astype(int), C

    # ---- start ----------------------------------------------------------------------------
    def _start(self) -> np.ndarray:
        """``z`` at the start: robot errors 0, each session's frames and every entity from their
        closed-form starts (:attr:`frame_starts`: per session, None where it starts at the file's)."""
        kin = kinematics_for(self.layout)
        z = np.zeros(self.n_full)
        self.frame_starts = start_frames(self, z)
        T0 = [kin.fk(b.Q, self.layout.expand(z[self.sessions.columns[s]])) if b.type.needs_joints else None
              for b, s in zip(self.campaign.blocks, self.sessions.of_block)]
        for key, ent in self.campaign.entities.items():
            parts = [(b, T) for b, T in zip(self.campaign.blocks, T0)
                     if key in b.entities and hasattr(b.type, "start_parts")]
            if not parts:  # no type starts it in closed form: at 0
                continue
            value = parts[0][0].type.start_parts(ent, parts)
            if isinstance(value, tuple):  # (value, frame): the entity's reference data, the blocks' y (a plane's)
                value, frame = value
                self.campaign.entities[key] = ent = type(ent)(ent.kind, ent.name, ent.names, ent.angle, frame)
                for b, _ in parts:
                    b.Y[:] = frame
            z[self.entity_columns[key]] = value
        self._z_analysis = z.copy()  # the gauges are decided at the nominal robot's start
        self.tool_start = pivot_tool_start(self, z)
        return z

    # ---- vectors ----------------------------------------------------------------------------
    @property
    def kind(self) -> str:
        return self.formulation.kind

    @property
    def x0(self) -> np.ndarray:
        return self.z_start[self.kept].copy()

    def full(self, x) -> np.ndarray:
        """``z`` ``(n_full,)`` of variables ``x`` ``(n_x,)``."""
        z = self.z_start.copy()
        z[self.kept] = np.asarray(x, dtype=float)
        return z

    def to_full(self, x) -> np.ndarray:
        """Robot and frame errors ``dp`` ``(n,)`` of variables ``x``."""
        return self.full(x)[: self.layout.n]

    def nuisance(self, x) -> dict:
        """``{name: value}`` of the nuisance entries at ``x`` (length unit; tilts dimensionless)."""
        z = self.full(x)
        return dict(zip(self.nuisance_names, z[self.layout.n:].tolist()))

    # ---- evaluation ---------------------------------------------------------------------------
    def raw_blocks(self, z, jacobian: bool = True):
        """Per block: raw residual ``(M, rows)`` and Jacobian ``(M, rows, n_full)`` (or None)."""
        for ev, cols in zip(self._evals, self._cols):
            if not jacobian:
                yield ev.residual(z[cols]), None
                continue
            r, Jb = ev.residual_and_jacobian(z[cols])  # the block's session frames (and joint side), nuisance
            J = np.zeros((ev.m, ev.rows, self.n_full))
            J[:, :, cols] = Jb
            yield r, J

    def full_residual_and_jacobian(self, z, robust_weights=None):
        """Whitened residual ``(n_data,)`` and Jacobian ``(n_data, n_full)`` at ``z``."""
        rs, Js = [], []
        for b, (r, J) in zip(self.campaign.blocks, self.raw_blocks(z)):
            rs.append((r * b.weights).reshape(-1))
            Js.append((J * b.weights[:, :, None]).reshape(-1, self.n_full))
        return np.concatenate(rs), np.vstack(Js)

    def data_blocks(self, x, robust_weights=None, jacobian: bool = True):
        """Yield ``(start, stop, r, J)`` per evaluation block: rows ``start:stop`` of the stacked
        whitened residual and their Jacobian with respect to ``x`` (or None); ``robust_weights``
        ``(n_poses,)`` (IRLS, one per observation) multiply an observation's rows by their root."""
        z = self.full(x)
        if self._stack is not None and robust_weights is None:
            r, J = self._stack(z, jacobian)
            for lo, hi in self._stack.spans:
                yield lo, hi, r[lo:hi], (J[lo:hi] if jacobian else None)
            return
        sw = None if robust_weights is None else np.sqrt(np.asarray(robust_weights, dtype=float))
        for b, ev, cols, (sel, dst), a0, o0 in zip(self.campaign.blocks, self._evals, self._cols, self._x_cols,
                                                  self._row_start, self._obs_start):
            w_all = b.weights
            uniform = float(w_all.flat[0]) if sw is None and np.all(w_all == w_all.flat[0]) else None
            for a, c, rb, Jb in ev.each(z[cols], jacobian):  # the block's session frames (and joint side), nuisance
                lo, hi = a0 + a * ev.rows, a0 + c * ev.rows
                w = uniform if uniform is not None else w_all[a:c] if sw is None else w_all[a:c] * sw[o0 + a: o0 + c, None]
                r = (rb * w).reshape(-1)
                if not jacobian:
                    yield lo, hi, r, None
                    continue
                J = np.zeros((hi - lo, self.n_x))
                Jk = Jb[:, :, sel].reshape(hi - lo, len(sel))
                J[:, dst] = Jk * (uniform if uniform is not None else w.reshape(-1, 1))
                yield lo, hi, r, J

    def block_of_rows(self, lo: int) -> int:
        """Index of the campaign block that stacked row ``lo`` belongs to."""
        return int(np.searchsorted(self._row_start, lo, side="right") - 1)

    def block_row_start(self, b: int) -> int:
        """First stacked row of campaign block ``b``."""
        return int(self._row_start[b])

    def raw_residuals(self, x) -> list:
        """Unweighted residual ``(M, rows)`` of each block (length unit; radians for rotation rows;
        read-only views for small campaigns)."""
        z = self.full(x)
        if self._stack is not None:  # the remembered evaluation's rows when at x
            raw = self._stack.raw(z)
            return [raw[a: a + ev.m * ev.rows].reshape(ev.m, ev.rows) for a, ev in zip(self._row_start, self._evals)]
        out = []
        for ev, cols in zip(self._evals, self._cols):
            r = np.empty((ev.m, ev.rows))
            for a, c, rb, _ in ev.each(z[cols], jacobian=False):
                r[a:c] = rb
            out.append(r)
        return out

    def data_residual(self, x, robust_weights=None) -> np.ndarray:
        """Whitened data residual ``(n_data,)``."""
        if self._stack is not None and robust_weights is None:
            return self._stack(self.full(x), jacobian=False)[0]
        r = np.empty(self.n_data)
        for lo, hi, rb, _ in self.data_blocks(x, robust_weights, jacobian=False):
            r[lo:hi] = rb
        return r

    def data_residual_and_jacobian(self, x, robust_weights=None):
        """Whitened data residual ``(n_data,)`` and its Jacobian with respect to ``x`` ``(n_data, n_x)``."""
        if self._stack is not None and robust_weights is None:
            return self._stack(self.full(x))
        r = np.empty(self.n_data)
        J = np.empty((self.n_data, self.n_x))
        for lo, hi, rb, Jb in self.data_blocks(x, robust_weights):
            r[lo:hi], J[lo:hi] = rb, Jb
        return r, J

    def reduced_residual_and_jacobian(self, x, robust_weights=None):
        """The compressed pair ``r_c`` ``(n_x + 1 [+ n_x],)``, ``J_c = [R; 0]`` ``(n_x + 1 [+ n_x], n_x)``
        (:mod:`optcal.problem.reduction`: same norm, ``J^T J``, ``J^T r`` and steps), accumulated
        block by block (the damped steps then factor ``n_x + 1`` rows, not ``n_data``: measured
        cheaper already at 900 rows), regularization rows appended; the whole rows when there are
        barely more rows than unknowns."""
        if self.n_data <= 2 * (self.n_x + 1):
            return self.residual_and_jacobian(x, robust_weights)
        red = self._stack.reduction(self.full(x)) if self._stack is not None and robust_weights is None else None
        red = reduce(self, x, robust_weights) if red is None else red
        J_c = np.zeros((self.n_x + 1, self.n_x))
        J_c[: self.n_x] = red.R
        return self.with_regularization_rows(np.concatenate([red.qtr, [red.rho]]), J_c, x)

    def cost(self, x) -> float:
        """The formulation's cost: the robust loss of the observations' whitened norms (``1/2
        ||r||^2`` for the linear loss) + ``1/2 lam ||S_x x||^2``."""
        f = self.formulation
        if not f.is_robust:
            return self.objective(x)
        c = robust_cost(self.pose_norms(self.data_residual(x)), f.loss, f.loss_scale)
        if self.lam > 0:
            c += 0.5 * self.lam * float(np.sum((self.regularization_scaling * np.asarray(x)) ** 2))
        return c

    def pose_norms(self, r_data) -> np.ndarray:
        """Norm of each observation's whitened rows, ``(n_data,) -> (n_poses,)``."""
        r = np.asarray(r_data)
        return np.concatenate([np.linalg.norm(r[a: a + b.n_obs * b.rows].reshape(b.n_obs, b.rows), axis=1)
                               for b, a in zip(self.campaign.blocks, self._row_start)])

    def robust_weights(self, x) -> np.ndarray:
        """IRLS weights ``(n_poses,)`` of the formulation's loss (ones for the linear loss)."""
        f = self.formulation
        if not f.is_robust:
            return np.ones(self.n_poses)
        return irls_weights(self.pose_norms(self.data_residual(x)), f.loss, f.loss_scale)

    # ---- symbolic model (nlpsol back ends) ----------------------------------------------------
    @property
    def structure_key(self) -> tuple:
        """Hashable shape of the symbolic model (:mod:`optcal.measures.symbolic`)."""
        return symbolic.structure_key(self)

    def casadi_model(self):
        return build_casadi_model(self.structure_key)

    def casadi_parameters(self, robust_weights=None) -> np.ndarray:
        return symbolic.casadi_parameters(self, robust_weights)

    def roundoff_residual_norm(self) -> float:
        mag = [np.maximum(np.abs(b.Y[:, : b.rows]) if b.Y.shape[1] >= b.rows else 1.0, 1.0) * b.weights
               for b in self.campaign.blocks]
        return float(np.finfo(float).eps * np.sqrt(sum(float(np.sum(m * m)) for m in mag)))

    def __repr__(self) -> str:
        return (f"CampaignProblem(robot={self.robot.name!r}, blocks={len(self.campaign.blocks)}, "
                f"n_x={self.n_x}, rows={self.n_data})")
