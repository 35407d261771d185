"""Studies: problem files (:mod:`.schema`), simulated data (:mod:`.simulate`), Monte Carlo
trials on serial / process / Dask executors (:mod:`.runner`, :mod:`.executors`) and their
statistics (:mod:`.stats`). Real-data studies (``kind: real_data``) live in :mod:`.realdata`,
pose-selection studies in :mod:`.pose_selection`; :mod:`.kinds` maps a file's ``kind`` to its
parser, runner and report.

>>> from optcal.study import load_problem, run_study
>>> spec = load_problem("problems/zhang2022_noise.yaml")
>>> results, timings = run_study(spec, "out", progress=True)

Names load on first use (:mod:`optcal.lazy`), so ``optcal.study.executors`` can be imported
without the runner and its numerics.
"""
from ..lazy import lazy_exports

_EXPORTS = {
    **dict.fromkeys(("KINDS", "RunOptions", "StudyKind", "StudyResult", "run_simulation", "study_kind"),
                     "optcal.study.kinds"),
    **dict.fromkeys(("DaskExecutor", "ProcessExecutor", "SerialExecutor", "default_workers",
                     "make_executor"), "optcal.study.executors"),
    **dict.fromkeys(("StudyInterrupted", "aggregate", "run_chunk", "run_study", "run_trial"),
                     "optcal.study.runner"),
    **dict.fromkeys(("load_problem", "parse_problem"), "optcal.study.schema"),
    **dict.fromkeys(("StudySpec",), "optcal.study.spec"),
    **dict.fromkeys(("TrialData", "simulate_trial"), "optcal.study.simulate"),
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
