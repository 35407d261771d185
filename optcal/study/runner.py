"""The study runner: trials -> journal -> ``results.json`` (+ ``timings.json``).

One trial (:func:`run_trial`) simulates its data (:func:`optcal.study.simulate.simulate_trial`),
runs the redundancy analysis of its calibration poses once, then every grid entry
(formulation x solver) on the same data, and measures the validation position error before
calibration (nominal robot) and after (identified robot), in the robot length unit. Its
*record* is plain JSON data; floats survive a JSON round trip exactly, so a record read back
from the journal equals the one computed.

Journal (``OUTDIR/journal/``, :mod:`optcal.study.journal`)
    ``meta.json`` names the study fingerprint (:attr:`StudySpec.fingerprint`); every finished
    chunk of trials is written atomically as ``c<case>-t<first>-<last>.json`` and carries the
    fingerprint and a checksum of its records. An interrupted run keeps these files;
    ``resume=True`` reads them and runs only the missing trials, and refuses (naming it) a chunk
    whose fingerprint or checksum does not match. A fresh run clears the journal first.

Outputs
    ``results.json`` and ``timings.json`` (and the caller's report and figures) are staged and
    swapped in when the study has finished (:mod:`optcal.study.output_set`), so a study that
    fails late leaves the previous results of its folder as they were.

Reproducibility
    ``results.json`` is built from the records sorted by (case, trial)
    (:func:`optcal.study.aggregate.aggregate`); it holds no wall times,
    executor names or worker counts, so it is bit-identical across runs, executors and worker
    counts. Timings go to ``timings.json``.
"""
from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from ..errors import DataError, OptcalError, ProblemError
from ..jsonable import to_jsonable
from ..solvers.base import Status
from .aggregate import save_results
from .journal import Journal, StudyInterrupted
from .output_set import OutputSet, study_inputs
from .spec import StudySpec
from .simulate import position_errors, rotation_errors, simulate_trial
from .stats import error_summary

_CONTEXTS: dict = {}


# ---- per worker ------------------------------------------------------------------------------

class _Context:
    """What a worker builds once per study: layout, solver instances, formulations."""

    def __init__(self, spec: StudySpec):
        from ..problem import Formulation
        from ..solvers import get_solver

        self.spec = spec
        self.layout = spec.layout
        self.calibration_layout = spec.calibration_layout  # params / fix of the problem file
        self.embedding = self.layout.embedding(self.calibration_layout)
        self.solvers = {e.solver: get_solver(e.solver) for e in spec.grid}
        self.formulations = {
            e.label: Formulation(e.formulation, lam=e.lam,
                                 bounds=None if e.bounds is None else dict(e.bounds),
                                 loss=e.loss, loss_scale=e.loss_scale, rtol=e.rtol, keep=spec.keep)
            for e in spec.grid}
        # entries of equal formulation settings share one problem per trial (solving never mutates it)
        first = {}
        self.same_problem = {e.label: first.setdefault(
            (e.formulation, e.lam, None if e.bounds is None else tuple(sorted(dict(e.bounds).items())),
             e.loss, e.loss_scale, e.rtol), e.label) for e in spec.grid}
        self._analysis = None

    @property
    def study_analysis(self):
        """Redundancy analysis of the layout once per study (``analysis: study``): on 200 poses
        drawn like the calibration poses (fixed seed), or on all measured joint vectors."""
        if self._analysis is None:
            from ..analysis.numeric import identifiability
            from .simulate import fixed_rng, sample_poses

            spec = self.spec
            if spec.measured is not None:
                Q = np.asarray(spec.measured.q, dtype=float)
            elif spec.calibration.sampler == "uniform":
                Q = sample_poses(spec, spec.calibration, fixed_rng(spec, "calibration"), max(200, spec.calibration.count))
            else:
                Q = sample_poses(spec, spec.calibration, fixed_rng(spec, "calibration"))
            self._analysis = identifiability(self.layout, spec.measure, Q=Q, prefer=spec.keep)
        return self._analysis


def _context(spec: StudySpec) -> _Context:
    key = spec.fingerprint
    ctx = _CONTEXTS.get(key)
    if ctx is None:
        _CONTEXTS.clear()
        ctx = _CONTEXTS[key] = _Context(spec)
    return ctx


def _floats(a) -> list:
    return [float(v) for v in np.ravel(a)]


def _rows(a) -> list:
    return [[float(v) for v in row] for row in np.asarray(a)]


def _solve_entry(ctx: _Context, entry, data, analysis, history: bool, problems: dict) -> tuple:
    """Run one grid entry on one trial's data. ``problems``: this trial's problems by
    :attr:`_Context.same_problem` label (filled here).

    Returns
    -------
    part : dict
        The entry's part of the record.
    vectors : ndarray, shape (n_validation, 3), or None
        Validation position error vectors after calibration (None without an estimate).
    """
    from ..problem import CalibrationProblem
    from ..solvers import SolveOptions

    spec = ctx.spec
    layout = ctx.layout
    cal_layout = ctx.calibration_layout
    if cal_layout is not layout:
        analysis = None  # the study's analysis is of every parameter
    opts = {"max_iter": spec.iterations, "validation": data.validation if history else None,
            "extra": dict(entry.options)}
    if spec.tolerance is not None:
        opts["tol"] = spec.tolerance
    try:
        key = ctx.same_problem[entry.label]
        problem = problems.get(key)
        if problem is None:
            problem = problems[key] = CalibrationProblem(
                cal_layout, data.calibration, spec.measure, ctx.formulations[key], backend=spec.backend,
                analysis=analysis if entry.rtol is None else None)
        result = ctx.solvers[entry.solver].solve(problem, SolveOptions(**opts))
    except OptcalError as exc:
        return {"label": entry.label, "status": Status.ERROR.value, "reason": str(exc).splitlines()[0]}, None
    dp = ctx.embedding @ np.asarray(result.dp, dtype=float)  # fixed parameters: 0
    ok = bool(np.all(np.isfinite(dp)))
    vec = position_errors(spec, layout.expand(dp), data.validation) if ok else None
    rot = rotation_errors(spec, layout.expand(dp), data.validation) if ok else None
    out = {
        "label": entry.label, "status": result.status.value, "reason": result.reason,
        "iterations": int(result.iterations),
        "after": error_summary(np.linalg.norm(vec, axis=1)) if ok else None,
        "history": [h.validation_error for h in result.history] if history else [],
        "cost": [float(h.cost) if math.isfinite(h.cost) else None for h in result.history] if history else [],
        "dp": _floats(layout.to_file(dp)) if ok else None,
        "combinations": {k: float(v) for k, v in result.combinations.items()},
        "lambda": float(result.lam),
        "time_s": float(result.time_s),
    }
    if rot is not None:  # pose data: validation orientation error (rad)
        out["after_rotation"] = error_summary(rot)
    out = _mark_non_finite(out)
    return out, (vec if out["after"] is not None else None)


def run_trial(spec: StudySpec, case_index: int, trial: int) -> dict:
    """The record of one trial (see the module docstring).

    Returns
    -------
    dict
        ``case``, ``trial``, ``true_errors`` (file units, ``(n,)``) and ``true_combinations``
        (identifiable values of the true errors), ``before`` (validation error of the nominal
        robot), ``entries`` (one per grid entry: status, iterations, ``after``, per-iteration
        validation error ``history``, ``cost``, identified ``dp`` (file units), combinations,
        lambda, ``time_s``) and, for trial 0 of each case, ``detail`` (per-pose errors and
        vectors, validation positions, singular values of the identification Jacobian).
    """
    from ..analysis.numeric import identifiability
    from ..kinematics import kinematics_for, scaled_jacobian

    ctx = _context(spec)
    layout = ctx.layout
    case = spec.cases[case_index]
    data = _simulate(spec, case, trial)
    trial_analysis = None
    if spec.analysis == "trial" or trial == 0:
        try:
            trial_analysis = identifiability(layout, spec.measure, Q=data.calibration.q, prefer=spec.keep)
        except OptcalError:
            trial_analysis = None
    if spec.analysis == "trial":
        analysis = trial_analysis
    else:
        try:
            analysis = ctx.study_analysis
        except OptcalError:
            analysis = None
    before_vec = position_errors(spec, layout.nominal_kinematic, data.validation)
    _check_finite_data(spec, case, trial, data, before_vec)
    history = trial < spec.history_trials
    problems = {}
    solved = [_solve_entry(ctx, e, data, analysis, history, problems) for e in spec.grid]
    entries = [part for part, _ in solved]
    record = {"case": int(case_index), "trial": int(trial),
              "true_errors": None if data.dp_true is None else _floats(layout.to_file(data.dp_true)),
              "true_combinations": None,
              "before": error_summary(np.linalg.norm(before_vec, axis=1)),
              "entries": entries}
    before_rot = rotation_errors(spec, layout.nominal_kinematic, data.validation)
    if before_rot is not None:
        record["before_rotation"] = error_summary(before_rot)
    if analysis is not None and data.dp_true is not None:
        kept_idx = layout.indices(analysis.kept)
        comb = analysis.combination @ data.dp_true
        full = np.zeros(layout.n)
        full[kept_idx] = comb
        vals = layout.to_file(full)[kept_idx]
        record["true_combinations"] = {n: float(v) for n, v in zip(analysis.kept, vals)}
    if trial == 0:
        detail = {"validation_positions": _rows(data.validation.positions),
                  "before_vectors": _rows(before_vec),
                  "after_vectors": {part["label"]: _rows(vec) for part, vec in solved if vec is not None},
                  "singular_values": None, "rank": None, "kept": None, "dropped": None}
        if trial_analysis is not None:
            a = trial_analysis
            detail.update(singular_values=_floats(a.singular_values), rank=int(a.rank), kept=list(a.kept),
                          dropped=list(a.dropped), combinations=a.combinations_file_units(),
                          condition_number=float(a.condition_number))
        else:
            J = kinematics_for(layout).identification_jacobian(data.calibration.q, layout, spec.measure)
            detail["singular_values"] = _floats(np.linalg.svd(scaled_jacobian(J, layout, spec.measure),
                                                              compute_uv=False))
        record["detail"] = detail
    return to_jsonable(record)


def _trial_error(spec, case, trial, fieldname, what) -> ProblemError:
    return ProblemError(f"problem file '{spec.path}', field '{fieldname}': {what} are not finite in "
                        f"trial {trial} (case {case.label}); use smaller values")


def _simulate(spec, case, trial):
    """:func:`simulate_trial`, whose non-finite measurements (a DataError of MeasurementSet) are
    blamed on the problem file's noise and true errors."""
    try:
        return simulate_trial(spec, trial, case)
    except DataError:
        raise _trial_error(spec, case, trial, "noise", "the simulated measurements (noise plus the "
                                                        "true errors' motion)") from None


def _check_finite_data(spec, case, trial, data, before_vec) -> None:
    """ProblemError at the first trial whose simulated data are not finite, naming the field."""
    if data.dp_true is not None and not np.all(np.isfinite(data.dp_true)):
        raise _trial_error(spec, case, trial, "true_errors", "the true errors")
    if not np.all(np.isfinite(before_vec)):
        raise _trial_error(spec, case, trial, "true_errors", "the validation errors of the nominal robot")


def _mark_non_finite(part: dict) -> dict:
    """A grid entry's part whose lambda or errors after calibration overflowed (a diverged solve):
    status ``error`` with the reason, no estimate; counted in the entry's status, left out of its
    statistics. Returns ``part``."""
    values = [part.get("lambda")] + list((part.get("after") or {}).values())
    if all(math.isfinite(v) for v in values if isinstance(v, float)):
        return part
    part.update(status=Status.ERROR.value, reason="not finite after calibration (lambda or errors overflow)",
                after=None, dp=None)
    part.pop("after_rotation", None)
    return part


def run_chunk(spec: StudySpec, chunk) -> list:
    """Records of the tasks ``chunk`` (list of ``(case, trial)``), in that order."""
    return [run_trial(spec, int(c), int(t)) for c, t in chunk]


# ---- running ---------------------------------------------------------------------------------

def chunk_tasks(tasks, n_workers: int, max_chunk: int = 25) -> list:
    """Split ``tasks`` ``[(case, trial), ...]`` into chunks of consecutive trials of one case."""
    if not tasks:
        return []
    size = max(1, min(max_chunk, math.ceil(len(tasks) / (4 * max(1, n_workers)))))
    chunks, cur = [], []
    for t in tasks:
        if cur and (len(cur) == size or cur[-1][0] != t[0] or cur[-1][1] + 1 != t[1]):
            chunks.append(cur)
            cur = []
        cur.append(t)
    chunks.append(cur)
    return chunks


def run_study_results(spec: StudySpec, outdir, *, executor=None, resume: bool = False, progress: bool = False,
                      outputs=None):
    """Run (or resume) a study and write ``results.json`` and ``timings.json`` under ``outdir``.

    Parameters
    ----------
    spec : StudySpec
    outdir : str or Path
    executor : SerialExecutor, ProcessExecutor or DaskExecutor, optional
        Default: :func:`optcal.study.executors.make_executor` with its defaults.
    resume : bool
        Keep the trials of the journal and run only the missing ones.
    progress : bool
        Show a tqdm progress bar on stderr.
    outputs : OutputSet, optional
        Stage ``results.json`` and ``timings.json`` in this set and leave the commit to the
        caller (who adds the report). Default: a set of ``outdir`` committed here; either way the
        previous results of ``outdir`` are replaced only when the study has finished.

    Returns
    -------
    results : SimulationResults
        What ``results.json`` holds (:mod:`optcal.study.simulation_results`).
    timings : dict
        What ``timings.json`` holds.

    Raises
    ------
    StudyInterrupted
        On Ctrl-C; the finished trials stay in the journal.
    """
    import time

    from .executors import make_executor

    outdir = Path(outdir)
    own_outputs = outputs is None
    if own_outputs:
        outputs = OutputSet(outdir, study_inputs(spec))
    journal = Journal(outdir, spec)
    done = journal.load() if resume else {}
    own_executor = executor is None
    if executor is None:
        executor = make_executor(n_tasks=spec.trials * len(spec.cases))
    prepare = getattr(executor, "prepare", None)
    if prepare is not None:
        prepare()
    if not resume:
        journal.clear()
    journal.start()
    all_tasks = [(c, t) for c in range(len(spec.cases)) for t in range(spec.trials)]
    tasks = [t for t in all_tasks if t not in done]
    chunks = chunk_tasks(tasks, getattr(executor, "workers", 1))
    bar = None
    if progress:
        import sys

        from tqdm import tqdm

        bar = tqdm(total=len(all_tasks), initial=len(all_tasks) - len(tasks), unit="trial",
                   desc=spec.name, file=sys.stderr, disable=None)
    start = time.perf_counter()
    run = functools.partial(run_chunk, spec)
    warmup = functools.partial(run_chunk, spec, chunks[0][:1]) if chunks else None  # built before forking
    results_iter = executor.map(run, chunks, warmup=warmup)
    try:
        for chunk, records in results_iter:
            journal.write(records)
            for r in records:
                done[(r["case"], r["trial"])] = r
            if bar is not None:
                bar.update(len(records))
    except KeyboardInterrupt:
        wanted = set(all_tasks)
        kept = sum(1 for k in done if k in wanted)
        raise StudyInterrupted(kept, len(all_tasks), journal.dir) from None
    finally:
        results_iter.close()  # stops the pool / cancels the cluster's pending chunks
        if bar is not None:
            bar.close()
        if own_executor:
            executor.close()
    results, timings = save_results(spec, [done[t] for t in all_tasks], time.perf_counter() - start, executor,
                                    len(tasks), outputs.start())
    if own_outputs:
        outputs.commit()
    return results, timings


def run_study(spec: StudySpec, outdir, **options):
    """:func:`run_study_results` with the results as their ``results.json`` document (a dict)."""
    results, timings = run_study_results(spec, outdir, **options)
    return results.to_json(), timings
