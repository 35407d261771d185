"""Studies: problem files (:mod:`.schema`), simulated data (:mod:`.simulate`), Monte Carlo
trials on serial / process / Dask executors (:mod:`.runner`, :mod:`.executors`) and their
statistics (:mod:`.stats`). Real-data studies (``kind: real_data``) live in :mod:`.realdata`,
pose-selection studies in :mod:`.pose_selection`; :mod:`.kinds` maps a file's ``kind`` to its
parser, runner and report.

>>> from optcal.study import load_problem, run_study
>>> spec = load_problem("problems/zhang2022_noise.yaml")
>>> results, timings = run_study(spec, "out", progress=True)   # results.json document, timings.json
"""
from .kinds import KINDS, RunOptions, StudyKind, StudyResult, study_kind
from .executors import DaskExecutor, ProcessExecutor, SerialExecutor, default_workers, make_executor
from .runner import StudyInterrupted, aggregate, run_chunk, run_study, run_trial
from .schema import load_problem, parse_problem
from .spec import StudySpec
from .simulate import TrialData, simulate_trial

__all__ = ["KINDS", "RunOptions", "StudyKind", "StudyResult", "study_kind", "DaskExecutor", "ProcessExecutor", "SerialExecutor", "StudyInterrupted", "StudySpec", "TrialData",
           "aggregate", "default_workers", "load_problem", "make_executor", "parse_problem", "run_chunk",
           "run_study", "run_trial", "simulate_trial"]
