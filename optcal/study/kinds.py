"""Study kinds: the one table ``kind`` -> (parser, runner, report) that ``optcal run`` calls.

A problem file's ``kind`` (default ``simulation``) picks its :class:`StudyKind`:

* ``simulation``: :func:`optcal.study.schema.parse_problem`, :func:`run_simulation`
  (Monte Carlo trials, :func:`optcal.study.runner.run_study`), :func:`optcal.report.write_report`;
* ``real_data``: :func:`optcal.study.realdata.parse_real_study`,
  :func:`optcal.study.realdata.run_parsed_real_study`;
* ``pose_selection``: :func:`optcal.study.pose_selection.parse_pose_selection`,
  :func:`optcal.study.pose_selection.run_parsed_pose_selection`.

Every runner writes ``OUTDIR/results.json``, ``timings.json``, ``report.md`` (and figures) as one
output set and returns a :class:`StudyResult`: the ``results.json`` content plus typed
attributes for callers (the CLI reads those, never the document's ``kind``).

The kinds' modules are imported when a kind is parsed or run (the report stack loads
matplotlib, the runners CasADi): ``optcal run --help`` loads neither.

>>> kind = study_kind(doc, "problems/zhang2022_noise.yaml")
>>> result = kind.run(kind.parse(doc, path, RunOptions()), path, "out", RunOptions())
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..errors import ProblemError


@dataclass(frozen=True)
class RunOptions:
    """How to run a study (``optcal run`` options).

    Attributes
    ----------
    workers : int or None
        Local worker processes (None: the executor's default).
    dask : str or None
        Dask scheduler address or ``'local'``.
    trials : int or None
        Overrides the file's trials (simulation and pose-selection studies).
    resume : bool
        Keep the journaled trials and run the missing ones.
    progress : bool
        Show progress bars on stderr.
    """

    workers: int | None = None
    dask: str | None = None
    trials: int | None = None
    resume: bool = False
    progress: bool = False


@dataclass(frozen=True)
class StudyResult:
    """What a study runner returns.

    Attributes
    ----------
    kind : str
        The study kind (a key of :data:`KINDS`).
    name : str
        The study's name.
    outdir : Path
        The output folder.
    results : dict
        What ``OUTDIR/results.json`` holds (bit-identical across runs).
    timings : dict
        What ``OUTDIR/timings.json`` holds (wall times, executor).
    report : Path
        ``OUTDIR/report.md``.
    figures : tuple of Path
        The figures written.
    """

    kind: str
    name: str
    outdir: Path
    results: dict = field(repr=False)
    timings: dict = field(repr=False)
    report: Path
    figures: tuple = ()

    @property
    def results_path(self) -> Path:
        """``OUTDIR/results.json``."""
        return self.outdir / "results.json"


@dataclass(frozen=True)
class StudyKind:
    """One study kind: how its problem file is parsed, run and reported.

    Attributes
    ----------
    name : str
        The ``kind`` value of its problem files.
    parse : callable
        ``parse(doc, path, options) -> spec``; raises ProblemError (one line) on a bad file.
    run : callable
        ``run(spec, path, outdir, options) -> StudyResult``; writes every output.
    report : callable
        ``report(results, outdir)``: writes ``report.md`` (and figures) from a ``results.json``
        document (the function the runner uses).
    """

    name: str
    parse: Callable[[Any, Any, RunOptions], Any]
    run: Callable[[Any, Any, Any, RunOptions], StudyResult]
    report: Callable[[dict, Any], Any]


# ---- simulation ------------------------------------------------------------------------------

def _parse_simulation(doc, path, options: RunOptions):
    from .schema import parse_problem

    spec = parse_problem(doc, path)
    return spec if options.trials is None else spec.with_trials(options.trials)


def _simulation_report(results, outdir, timings=None, figures: bool = True) -> dict:
    from ..report import write_report

    return write_report(results, outdir, timings, figures=figures)


def run_simulation(spec, path, outdir, options: RunOptions = RunOptions()) -> StudyResult:
    """Run a simulation study (Monte Carlo trials on the executor of ``options``) and write its
    results, timings, report and figures as one output set."""
    from .executors import make_executor
    from .output_set import OutputSet
    from .runner import run_study, study_inputs

    outdir = Path(outdir)
    with OutputSet(outdir, study_inputs(spec)) as outputs:  # the previous set stays until the end
        executor = make_executor(options.workers, options.dask, n_tasks=spec.trials * len(spec.cases))
        try:
            results, timings = run_study(spec, outdir, executor=executor, resume=options.resume,
                                         progress=options.progress, outputs=outputs)
        finally:
            executor.close()
        staged = _simulation_report(results, outputs.start(), timings, figures=spec.figures)
        outputs.commit()
    return StudyResult("simulation", results["problem"]["name"], outdir, results, timings,
                       Path(outputs.final(staged["report"])),
                       tuple(Path(outputs.final(f)) for f in staged["figures"]))


# ---- real data -------------------------------------------------------------------------------

def _parse_real(doc, path, options: RunOptions):
    from .realdata_file import parse_real_study

    return parse_real_study(doc, path)


def _run_real(spec, path, outdir, options: RunOptions) -> StudyResult:
    from .realdata import run_parsed_real_study

    outdir = Path(outdir)
    results = run_parsed_real_study(spec, path, outdir, options.progress)
    figures = sorted((outdir / "figures").glob("*.png")) if (outdir / "figures").is_dir() else []
    return StudyResult("real_data", results["name"], outdir, results, _timings(outdir),
                       outdir / "report.md", tuple(figures))


def _real_report(results, outdir):
    from ..report.real_data import write_real_data_report

    return write_real_data_report(results, outdir, (results.get("calibrated") or {}).get("file"))


# ---- pose selection --------------------------------------------------------------------------

def _parse_pose(doc, path, options: RunOptions):
    from .pose_selection import parse_pose_selection

    return parse_pose_selection(doc, path, options.trials)


def _run_pose(study, path, outdir, options: RunOptions) -> StudyResult:
    from .executors import make_executor
    from .pose_selection import run_parsed_pose_selection

    outdir = Path(outdir)
    executor = make_executor(options.workers, options.dask)
    try:
        results = run_parsed_pose_selection(study, path, outdir, executor=executor, resume=options.resume,
                                            progress=options.progress)
    finally:
        executor.close()
    figures = sorted((outdir / "figures").glob("*.png")) if (outdir / "figures").is_dir() else []
    return StudyResult("pose_selection", results["problem"]["name"], outdir, results, _timings(outdir),
                       outdir / "report.md", tuple(figures))


def _pose_report(results, outdir):
    from ..report.pose_selection import write_pose_selection_report

    return write_pose_selection_report(results, outdir)


def _timings(outdir) -> dict:
    import json

    p = Path(outdir) / "timings.json"
    return json.loads(p.read_text(encoding="utf-8")) if p.is_file() else {}


KINDS = {
    "simulation": StudyKind("simulation", _parse_simulation, run_simulation, _simulation_report),
    "real_data": StudyKind("real_data", _parse_real, _run_real, _real_report),
    "pose_selection": StudyKind("pose_selection", _parse_pose, _run_pose, _pose_report),
}
"""Every study kind, by its problem files' ``kind`` value."""


def study_kind(doc, path="<problem>") -> StudyKind:
    """The :class:`StudyKind` of a parsed problem document (``kind`` absent: simulation).

    Raises
    ------
    ProblemError
        ``kind`` is not one of :data:`KINDS`.
    """
    kind = doc.get("kind", "simulation") if isinstance(doc, dict) else "simulation"
    if not isinstance(kind, str) or kind not in KINDS:
        raise ProblemError(f"problem file '{path}', field 'kind': expected one of "
                           f"{', '.join(KINDS)}, got {kind!r}")
    return KINDS[kind]
