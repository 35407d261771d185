"""The study runner: trials -> journal -> ``results.json`` (+ ``timings.json``).

One trial (:func:`run_trial`) simulates its data (:func:`optcal.study.simulate.simulate_trial`),
runs the redundancy analysis of its calibration poses once, then every grid entry
(formulation x solver) on the same data, and measures the validation position error before
calibration (nominal robot) and after (identified robot), in the robot length unit. Its
*record* is plain JSON data; floats survive a JSON round trip exactly, so a record read back
from the journal equals the one computed.

Journal (``OUTDIR/journal/``)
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
    ``results.json`` is built from the records sorted by (case, trial); it holds no wall times,
    executor names or worker counts, so it is bit-identical across runs, executors and worker
    counts. Timings go to ``timings.json``.
"""
from __future__ import annotations

import json
import math
import platform
from importlib import metadata
from pathlib import Path

import numpy as np

from .. import __version__
from ..errors import DataError, OptcalError, ProblemError
from ..io_atomic import write_json_atomic, write_text_atomic
from ..io_read import file_sha256, read_text
from .schema import StudySpec
from .simulate import position_errors, rotation_errors, simulate_trial
from .stats import error_summary, mean_curve, parameter_stats, summarize

JOURNAL = "journal"
DEPENDENCIES = ("numpy", "scipy", "casadi", "cvxpy", "clarabel", "matplotlib", "pyyaml", "tqdm", "dask",
                "distributed")

_CONTEXTS: dict = {}


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: ``done`` of ``total`` trials are kept in ``journal``."""

    def __init__(self, done: int, total: int, journal: Path):
        super().__init__(f"{done} of {total} trials kept in {journal}")
        self.done, self.total, self.journal = done, total, journal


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


def _solve_entry(ctx: _Context, entry, data, analysis, history: bool, problems: dict) -> dict:
    """Run one grid entry on one trial's data; the entry's part of the record. ``problems``:
    this trial's problems by :attr:`_Context.same_problem` label (filled here)."""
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
        return {"label": entry.label, "status": "error", "reason": str(exc).splitlines()[0]}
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
    if ok:
        out["_vectors"] = vec
    return _mark_non_finite(out)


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
    entries = [_solve_entry(ctx, e, data, analysis, history, problems) for e in spec.grid]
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
                  "after_vectors": {e["label"]: _rows(e["_vectors"]) for e in entries if "_vectors" in e},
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
    for e in entries:
        e.pop("_vectors", None)
    return _clean(record)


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
    part.update(status="error", reason="not finite after calibration (lambda or errors overflow)",
                after=None, dp=None)
    part.pop("_vectors", None)
    part.pop("after_rotation", None)
    return part


def _clean(obj):
    """Plain JSON data: numpy scalars to Python numbers, non-finite floats to None."""
    kind = type(obj)
    if kind is float:  # the common cases first (a record holds thousands of floats)
        return obj if math.isfinite(obj) else None
    if kind is str or kind is int or obj is None:
        return obj
    if kind is list and all(type(v) is float and math.isfinite(v) for v in obj):
        return list(obj)
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def run_chunk(spec: StudySpec, chunk) -> list:
    """Records of the tasks ``chunk`` (list of ``(case, trial)``), in that order."""
    return [run_trial(spec, int(c), int(t)) for c, t in chunk]


# ---- journal ---------------------------------------------------------------------------------

class Journal:
    """Finished trials of a study under ``OUTDIR/journal`` (see the module docstring).

    A chunk file holds ``{"format", "fingerprint", "checksum", "records"}``: the study's
    :attr:`~optcal.study.schema.StudySpec.fingerprint` (problem, robot, data, settings and the
    seeds every trial's seeds derive from) and the SHA-256 of its records, so :meth:`load`
    refuses, naming the file, a chunk of another study, a hand-edited one or a foreign file.
    """

    FORMAT = 2

    def __init__(self, outdir, spec: StudySpec):
        self.dir = Path(outdir) / JOURNAL
        self.spec = spec

    def _chunk_files(self):
        return sorted(self.dir.glob("c*-t*.json")) if self.dir.is_dir() else []

    def _refuse(self, f, why):
        raise ProblemError(f"--resume: journal chunk '{f}' {why}; run without --resume (it starts "
                           f"afresh) or use another -o")

    def clear(self) -> None:
        for f in self._chunk_files() + [self.dir / "meta.json"]:
            if f.is_symlink() or (f.exists() and not f.is_file()):
                raise ProblemError(f"output folder '{self.dir.parent}': '{JOURNAL}/{f.name}' is not a "
                                   f"regular file; remove it or choose another -o")
            f.unlink(missing_ok=True)

    def start(self) -> None:
        write_json_atomic(self.dir / "meta.json", {"fingerprint": self.spec.fingerprint,
                                                   "optcal": __version__, "problem": self.spec.name})

    def load(self) -> dict:
        """``{(case, trial): record}`` of a previous run of the same study.

        Raises
        ------
        ProblemError
            The journal belongs to another problem or settings, or a chunk is unreadable, of
            another study, or modified (its checksum does not match).
        """
        meta = self.dir / "meta.json"
        chunks = self._chunk_files()
        if meta.exists():
            try:
                info = json.loads(read_text(meta, "journal file", ProblemError, limit=2**20))
            except ValueError:
                info = None
            if not isinstance(info, dict) or info.get("fingerprint") != self.spec.fingerprint:
                raise ProblemError(f"--resume: '{self.dir}' holds trials of a different problem or "
                                   f"settings; run without --resume (it starts afresh) or use another -o")
        out = {}
        for f in chunks:
            for r in self._read_chunk(f):
                out[(int(r["case"]), int(r["trial"]))] = r
        return out

    def _read_chunk(self, f) -> list:
        try:
            doc = json.loads(read_text(f, "journal chunk", ProblemError))
        except ValueError:
            self._refuse(f, "is not valid JSON")
        if not isinstance(doc, dict) or doc.get("format") != self.FORMAT or "records" not in doc:
            self._refuse(f, "is not a journal chunk of this optcal version")
        if doc.get("fingerprint") != self.spec.fingerprint:
            self._refuse(f, "belongs to another problem, settings or seeds (fingerprint differs)")
        records = doc["records"]
        if doc.get("checksum") != _checksum(records):
            self._refuse(f, "was modified after it was written (checksum differs)")
        for r in records:
            if not (isinstance(r, dict) and isinstance(r.get("case"), int) and isinstance(r.get("trial"), int)
                    and 0 <= r["case"] < len(self.spec.cases) and r["trial"] >= 0):
                self._refuse(f, "holds a trial that is not of this study")
        return records

    def write(self, records) -> None:
        """Write one chunk atomically as canonical (sorted, compact) JSON: the records are
        encoded once, by the C encoder, for both the checksum and the file."""
        c = records[0]["case"]
        first, last = records[0]["trial"], records[-1]["trial"]
        text = _canonical(records)
        head = _canonical({"checksum": _sha256(text), "fingerprint": self.spec.fingerprint,
                           "format": self.FORMAT})
        write_text_atomic(self.dir / f"c{c:03d}-t{first:07d}-{last:07d}.json",
                          f'{head[:-1]},"records":{text}}}\n')


def _canonical(obj) -> str:
    """Sorted-key compact JSON (json's C encoder; non-finite floats refused)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _sha256(text: str) -> str:
    import hashlib

    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _checksum(records) -> str:
    """SHA-256 of the canonical JSON of ``records``."""
    return _sha256(_canonical(records))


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


def run_study(spec: StudySpec, outdir, *, executor=None, resume: bool = False, progress: bool = False,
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
    results : dict
        What ``results.json`` holds.
    timings : dict
        What ``timings.json`` holds.

    Raises
    ------
    StudyInterrupted
        On Ctrl-C; the finished trials stay in the journal.
    """
    import time

    from .executors import make_executor

    from .output_set import OutputSet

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
    results_iter = executor.map_chunks(spec, chunks)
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
    elapsed = time.perf_counter() - start
    records = [done[t] for t in all_tasks]
    results = aggregate(spec, records)
    timings = timing_summary(spec, records, elapsed, executor, len(tasks))
    stage = outputs.start()
    write_json_atomic(stage / "results.json", results)
    write_json_atomic(stage / "timings.json", timings)
    if own_outputs:
        outputs.commit()
    return results, timings


def study_inputs(spec: StudySpec) -> list:
    """The files a study reads (problem, robot, measurement file), for the output checks."""
    files = [spec.path, spec.robot.source]
    if spec.measured is not None:
        files.append(spec.measured.source)
    return [f for f in files if f]


# ---- aggregation -----------------------------------------------------------------------------

def versions() -> dict:
    """optcal's, Python's and the dependencies' versions (those installed)."""
    out = {"optcal": __version__, "python": platform.python_version()}
    for name in DEPENDENCIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def _problem_info(spec: StudySpec) -> dict:
    digest = file_sha256(spec.path)
    layout = spec.layout
    return {"name": spec.name, "description": spec.description, "file": spec.path, "sha256": digest,
            "robot": spec.robot.name, "robot_file": spec.robot.source, "measure": spec.measure,
            "base": spec.base, "tool": spec.tool, "backend": spec.backend, "iterations": spec.iterations,
            "calibration_poses": spec.calibration.count, "validation_poses": spec.validation.count,
            "sampler": spec.calibration.sampler, "parameters": list(layout.names),
            "units": {n: layout.unit_of(n) for n in layout.names},
            "length_unit": spec.robot.length_unit, "sweep": spec.sweep_key,
            "document": json.loads(spec.document)}


def _seeds(spec: StudySpec) -> dict:
    from .schema import STREAMS

    return {"seed": spec.seed, "trials": spec.trials,
            "streams": {s: spec.stream_seed(s) for s in STREAMS},
            "scheme": "numpy SeedSequence(entropy=streams[s], spawn_key=(trial,)) per stream and trial"}


def _entry_summary(spec, case_index, entry, records) -> dict:
    layout = spec.layout
    parts = [next(e for e in r["entries"] if e["label"] == entry.label) for r in records]
    good = [(r, p) for r, p in zip(records, parts) if p.get("after") is not None]
    statuses = {}
    for p in parts:
        statuses[p["status"]] = statuses.get(p["status"], 0) + 1
    before = {k: summarize([r["before"][k] for r in records]) for k in ("mean", "max", "rms")}
    after = {k: summarize([p["after"][k] for _, p in good]) for k in ("mean", "max", "rms")}
    first = parts[0]
    names_c = list(good[0][1].get("combinations", {})) if good else []
    out = {
        "label": entry.label, "case": spec.cases[case_index].label, "formulation": entry.formulation,
        "solver": entry.solver, "lambda": entry.lam, "loss": entry.loss,
        "bounds": None if entry.bounds is None else dict(entry.bounds),
        "before": {"mean": before["mean"]["mean"], "max": before["max"]["mean"], "rms": before["rms"]["mean"],
                   "stats": before},
        "after": {"mean": after["mean"]["mean"], "max": after["max"]["mean"], "rms": after["rms"]["mean"],
                  "stats": after},
        "status": dict(sorted(statuses.items())),
        "reason_trial0": first.get("reason"),
        "iterations": summarize([p.get("iterations") for p in parts]),
        "lambda_used": summarize([p.get("lambda") for p in parts]),
        "history": {"validation_mean": mean_curve([p.get("history", []) for p in parts]),
                    "trial0": first.get("history", []), "cost_trial0": first.get("cost", [])},
        "parameters": {"trial0": None if first.get("dp") is None else dict(zip(layout.names, first["dp"])),
                       **parameter_stats([p["dp"] for _, p in good], layout.names)},
        "combinations": {"trial0": first.get("combinations", {}),
                         **parameter_stats([[p["combinations"].get(k) for k in names_c] for _, p in good],
                                           names_c)},
        "per_trial": {"after_mean": [None if p.get("after") is None else p["after"]["mean"] for p in parts]},
        "rotation": _rotation_summary(records, parts),
    }
    return out


def _rotation_summary(records, parts):
    """Validation orientation error (rad) before / after over trials, pose studies only (else None):
    ``{"unit": "rad", "before": {mean, max, rms: summarize}, "after": {...}, "per_trial_after_mean"}``."""
    if not any("before_rotation" in r for r in records):
        return None
    after = [p["after_rotation"] for p in parts if p.get("after_rotation") is not None]
    return {"unit": "rad",
            "before": {k: summarize([r["before_rotation"][k] for r in records if "before_rotation" in r])
                       for k in ("mean", "max", "rms")},
            "after": {k: summarize([a[k] for a in after]) for k in ("mean", "max", "rms")},
            "per_trial_after_mean": [None if p.get("after_rotation") is None else p["after_rotation"]["mean"]
                                     for p in parts]}


def aggregate(spec: StudySpec, records) -> dict:
    """``results.json`` from the records of every (case, trial), sorted by case and trial."""
    layout = spec.layout
    cases = []
    entries = []
    for ci, case in enumerate(spec.cases):
        recs = sorted((r for r in records if r["case"] == ci), key=lambda r: r["trial"])
        detail = recs[0].get("detail", {})
        true0 = recs[0]["true_errors"]
        tc = [r["true_combinations"] for r in recs if r.get("true_combinations")]
        cases.append({
            "label": case.label, "noise_scale": case.noise_scale,
            "calibration_poses": case.calibration_poses or spec.calibration.count,
            "before": {k: summarize([r["before"][k] for r in recs]) for k in ("mean", "max", "rms")},
            "per_trial_before_mean": [r["before"]["mean"] for r in recs],
            "true_errors": {"trial0": None if true0 is None else dict(zip(layout.names, true0)),
                            **parameter_stats([r["true_errors"] for r in recs if r["true_errors"] is not None],
                                              layout.names)},
            "true_combinations": {"trial0": tc[0] if tc else None,
                                  **parameter_stats([[c[k] for k in tc[0]] for c in tc], list(tc[0]) if tc else [])},
            "trial0": detail,
        })
        entries.extend(_entry_summary(spec, ci, e, recs) for e in spec.grid)
    d0 = cases[0]["trial0"]
    return {
        "optcal_version": __version__, "versions": versions(), "problem": _problem_info(spec),
        "seeds": _seeds(spec), "trials": spec.trials, "robot": spec.robot.name, "measure": spec.measure,
        "parameters": list(layout.names), "length_unit": spec.robot.length_unit,
        "rank": d0.get("rank"), "identifiable": d0.get("kept"), "redundant": d0.get("dropped"),
        "combinations": d0.get("combinations", {}), "reference": dict(spec.reference),
        "cases": cases, "entries": entries,
    }


def timing_summary(spec, records, elapsed, executor, n_run) -> dict:
    """``timings.json``: wall time of this run, executor, solver times per entry."""
    per_entry = {}
    for r in records:
        for e in r["entries"]:
            if "time_s" in e:
                per_entry.setdefault(f"{spec.cases[r['case']].label} {e['label']}", []).append(e["time_s"])
    return {"elapsed_s": float(elapsed), "trials_run": int(n_run),
            "trials_per_s": float(n_run / elapsed) if elapsed > 0 and n_run else None,
            "executor": getattr(executor, "name", type(executor).__name__),
            "workers": int(getattr(executor, "workers", 1)),
            "solver_time_s": {k: summarize(v) for k, v in per_entry.items()}}
