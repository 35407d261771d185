"""A chunk of Monte Carlo trials at once: stacked simulation, solves and validation.

Every trial of a study has the same robot, formulation, parameter columns and Jacobian
structure; only the data differ. :func:`run_batched` therefore simulates the trials of a chunk
together (each trial by the one simulator, :func:`optcal.study.simulate.simulate_trial`, the
data stacked in one :class:`optcal.problem.stacked.StackedProblem` per formulation), asks the
solver of each batched grid entry for all of them at once
(:meth:`optcal.solvers.base.Solver.solve_batch`) and measures the validation errors the same
way; nothing is built per trial. A grid entry is batched when :func:`batched_entries` allows it:

* simulated position data (no measured file, no ``pose`` rows), evaluated by generated C or the
  CasADi VM (``backend: casadi-c | casadi``), no base/tool frames, every parameter calibrated,
  the redundancy analysis of the study (``analysis: study``);
* a formulation a stacked problem represents (``full`` or ``reduced`` without lambda, bounds,
  robust loss or ``rtol``) whose solver declares it can stack it without options
  (:meth:`Solver.can_batch`: ``paper`` on full and reduced, ``gauss-newton`` on reduced).

Other entries of the grid run per trial as before (:func:`optcal.study.trial.run_trial`'s
path) on the same data. A record does not depend on the chunk its trial ran in: the stacked
evaluation and linear algebra act on each trial's slice alone (tests:
``tests/study/test_batch.py``). ``time_s`` of a batched entry is its share of the chunk's solve
time (wall time per trial, amortized).
"""
from __future__ import annotations

import time

import numpy as np

from ..errors import OptcalError
from ..jsonable import to_jsonable
from ..measurement_types.registry import rotation_rows
from ..problem.stacked import ENGINES, KINDS, StackedKinematics, StackedProblem
from ..solvers import SolveOptions
from ..solvers.base import Solver
from ..solvers.registry import solver_class
from .simulate import TrialData
from .trial import (_check_finite_data, _mark_non_finite, _simulate, _solve_entry, _trial_error,
                    trial_analyses, trial_record)

def batched_entries(spec) -> tuple:
    """Labels of the grid entries of ``spec`` that :func:`run_batched` solves stacked (see the
    module docstring); empty when the study's set-up does not allow batching."""
    if (spec.measured is not None or rotation_rows(spec.measure) or spec.backend not in ENGINES or spec.base
            or spec.tool or spec.analysis != "study" or spec.calibration_layout is not spec.layout):
        return ()
    return tuple(e.label for e in spec.grid
                 if e.formulation in KINDS and e.lam is None and e.bounds is None and e.loss == "linear"
                 and e.rtol is None and solver_class(e.solver).can_batch(e.formulation, e.options))


class BatchContext:
    """What a worker builds once per study for batched chunks: the stacked kinematics with its
    maps, the solver instances, and per batched formulation its variable columns, scales and the
    layout indices."""

    def __init__(self, ctx, labels):
        spec = ctx.spec
        layout = ctx.layout
        self.labels = labels
        self.analysis = ctx.study_analysis  # an OptcalError here: no batching (batch_context)
        self.model = StackedKinematics(layout, spec.measure, spec.backend)
        self.solvers = ctx.solvers
        self.variables = {}
        for e in spec.grid:
            if e.label in labels and e.formulation not in self.variables:
                vl = self.analysis.reduced_layout if e.formulation == "reduced" else layout
                self.variables[e.formulation] = (tuple(vl.columns), vl.column_scales(), layout.indices(vl.names))
                self.model.prepare(tuple(vl.columns))
        self.kept_idx = layout.indices(self.analysis.kept)
        self.p0 = layout.nominal_kinematic


def batch_context(ctx):
    """The worker's :class:`BatchContext` (built on first use), or None when no entry is batched."""
    if not hasattr(ctx, "batch"):
        labels = batched_entries(ctx.spec)
        try:
            ctx.batch = BatchContext(ctx, labels) if labels else None
        except OptcalError:  # no study analysis: the per-trial path reports it entry by entry
            ctx.batch = None
    return ctx.batch


class StackedTrials:
    """The simulated data of ``K`` trials (:func:`optcal.study.simulate.simulate_trial`, stacked).

    Attributes
    ----------
    trials : list of int
    dp_true : ndarray, shape ``(K, n)``
    Q, Y : ndarray, shapes ``(K, M, N)`` and ``(K, M, 3)``: commanded joints and measured positions
    Q_val, Y_val : ndarray, shapes ``(K, V, N)`` and ``(K, V, 3)``: validation joints and true positions
    """

    def __init__(self, spec, case, trials):
        self.trials = list(trials)
        # the one simulator, per trial; non-finite measurements: run_trial's ProblemError (field 'noise')
        self._data = [_simulate(spec, case, t) for t in self.trials]
        self.dp_true = np.array([d.dp_true for d in self._data], dtype=float)
        self.Q = np.array([d.calibration.q for d in self._data], dtype=float)
        self.Y = np.array([d.calibration.positions for d in self._data], dtype=float)
        self.Q_val = np.array([d.validation.q for d in self._data], dtype=float)
        self.Y_val = np.array([d.validation.positions for d in self._data], dtype=float)

    def trial_data(self, k: int) -> TrialData:
        """Trial ``k`` of the chunk as :func:`simulate_trial` returned it."""
        return self._data[k]

    def check(self, spec, case, before) -> None:
        """The ProblemError of :func:`optcal.study.trial.run_trial` at the first trial whose data
        are not finite (measurements: field ``noise``; true errors or validation errors)."""
        K = len(self.trials)
        data_ok = np.logical_and.reduce([np.isfinite(a.reshape(K, -1).sum(axis=1))
                                         for a in (self.Q, self.Y, self.Q_val, self.Y_val)])
        if data_ok.all() and np.isfinite(self.dp_true.sum()) and np.isfinite(before.sum()):
            return
        for k, t in enumerate(self.trials):
            if not data_ok[k]:
                raise _trial_error(spec, case, t, "noise", "the simulated measurements (noise plus the "
                                                            "true errors' motion)")
            _check_finite_data(spec, case, t, self.dp_true[k], before[k])


def run_batched(spec, ctx, case_index: int, trials) -> list:
    """Records of ``trials`` (indices of case ``case_index``), the batched entries solved for all
    of them at once (see the module docstring), in the order of ``trials``."""
    bc = batch_context(ctx)
    case = spec.cases[case_index]
    data = StackedTrials(spec, case, trials)
    before = bc.model.positions(np.repeat(bc.p0[None], len(trials), axis=0), data.Q_val) - data.Y_val
    data.check(spec, case, before)
    history = [k for k, t in enumerate(trials) if t < spec.history_trials]
    stacked = {}  # per formulation, shared by its entries (the start's evaluation too)
    parts = {e.label: _entry_parts(spec, bc, data, e, history, stacked) for e in spec.grid if e.label in bc.labels}
    records = []
    for k, t in enumerate(trials):
        own = t == 0 or len(parts) < len(spec.grid)
        td = data.trial_data(k) if own else TrialData(t, data.dp_true[k], None, None)
        analysis, trial_analysis = trial_analyses(spec, ctx, td, t) if t == 0 else (bc.analysis, None)
        problems = {}
        maps = {} if t == 0 else None
        solved = [parts[e.label][k] if e.label in parts
                  else _solve_entry(ctx, e, td, analysis, t < spec.history_trials, problems, maps) for e in spec.grid]
        if maps is not None:  # trial 0's uncertainty maps need each batched entry's own Result
            for e in spec.grid:
                if e.label in parts:
                    _solve_entry(ctx, e, td, analysis, False, problems, maps)
            maps = {e.label: maps[e.label] for e in spec.grid if e.label in maps}  # grid order
        records.append(trial_record(spec, ctx, case_index, td, before[k], None, solved, analysis, trial_analysis,
                                    plain=parts, maps=maps))
    return records


def _entry_parts(spec, bc, data, entry, history, problems) -> list:
    """Per trial, ``(part, vectors)`` of :func:`optcal.study.trial._solve_entry` for a batched entry;
    ``problems``: the chunk's :class:`~optcal.problem.stacked.StackedProblem` by formulation (filled
    here), which the entry's solver solves for all trials at once."""
    columns, scales, var_idx = bc.variables[entry.formulation]
    sp = problems.get(entry.formulation)
    if sp is None:
        shared = not spec.calibration.vary or spec.calibration.sampler == "csv"
        sp = problems[entry.formulation] = StackedProblem.of(bc.model, entry.formulation, columns, scales, data.Q,
                                                             data.Y, shared_poses=shared)
    options = {"max_iter": spec.iterations}
    if spec.tolerance is not None:
        options["tol"] = spec.tolerance
    solver: Solver = bc.solvers[entry.solver]
    start = time.perf_counter()
    fit = solver.solve_batch(sp, SolveOptions(**options), history)
    time_s = (time.perf_counter() - start) / len(data.trials)
    layout = spec.layout
    K = len(data.trials)
    dp = np.zeros((K, layout.n))
    dp[:, var_idx] = fit.x
    ok = np.isfinite(dp.sum(axis=1))
    vectors = np.full((K, data.Y_val.shape[1], 3), np.nan)
    if ok.any():
        vectors[ok] = bc.model.positions(layout.expand(dp[ok]), data.Q_val[ok]) - data.Y_val[ok]
    errors = np.linalg.norm(vectors, axis=2)
    after = error_summaries(errors)
    comb = np.matmul(bc.analysis.combination, dp[:, :, None])[:, :, 0] * layout.file_factors()[bc.kept_idx]
    dp_file = layout.to_file(dp)
    plain = np.isfinite(comb.sum(axis=1) + dp_file.sum(axis=1)) & np.isfinite(errors.sum(axis=1))
    curves = _history_curves(layout, bc.model, data, var_idx, fit.history)
    out = []
    for k in range(K):
        h = curves.get(k)
        part = {"label": entry.label, "status": fit.status[k].value, "reason": fit.reason[k],
                "iterations": int(fit.iterations[k]),
                "after": after[k] if ok[k] else None,
                "history": [] if h is None else h[0], "cost": [] if h is None else h[1],
                "dp": dp_file[k].tolist() if ok[k] else None,
                "combinations": dict(zip(bc.analysis.kept, comb[k].tolist())),
                "lambda": 0.0, "time_s": time_s}
        part = _mark_non_finite(part if plain[k] else to_jsonable(part))
        out.append((part, vectors[k] if part["after"] is not None else None))
    return out


def error_summaries(E) -> list:
    """:func:`optcal.study.stats.error_summary` of each row of ``E`` ``(K, V)`` (the same row-wise
    reductions, so the same numbers), as a list of ``K`` dicts."""
    mean, top, rms = E.mean(axis=1), E.max(axis=1), np.sqrt((E * E).mean(axis=1))
    return [{"mean": a, "max": b, "rms": c} for a, b, c in zip(mean.tolist(), top.tolist(), rms.tolist())]


def _history_curves(layout, model, data, var_idx, history) -> dict:
    """``{k: (validation errors, costs)}`` per recorded iterate of the history trials ``k``
    (:attr:`optcal.solvers.base.IterationRecord.validation_error`, ``None`` where not finite)."""
    items = [(k, x, c) for k, recs in history.items() for x, c in recs]
    if not items:
        return {}
    X = np.zeros((len(items), layout.n))
    X[:, var_idx] = np.array([x for _, x, _ in items])
    finite = np.isfinite(X.sum(axis=1))
    X[~finite] = 0.0
    trial_of = np.array([k for k, _, _ in items])
    P = layout.expand(X)
    pos = model.positions(P, data.Q_val[trial_of], frames=False)
    err = np.mean(np.linalg.norm(pos - data.Y_val[trial_of], axis=2), axis=1)
    out = {}
    for j, (k, _, c) in enumerate(items):
        vals, costs = out.setdefault(k, ([], []))
        vals.append(float(err[j]) if finite[j] and np.isfinite(err[j]) else None)
        costs.append(c if np.isfinite(c) else None)
    return out
