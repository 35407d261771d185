"""Serial, process-pool and Dask runs give bit-identical results.json; Ctrl-C keeps finished
trials and resume reproduces the uninterrupted results."""
from __future__ import annotations

import json

import numpy as np
import pytest

from optcal.errors import ProblemError
from optcal.study import (DaskExecutor, ProcessExecutor, SerialExecutor, StudyInterrupted, load_problem,
                          run_study, simulate_trial)
from optcal.study.runner import chunk_tasks

from .test_schema import write_problem


@pytest.fixture(scope="module")
def problem(tmp_path_factory):
    d = tmp_path_factory.mktemp("problem")
    return write_problem(d, trials=6, grid=[{"formulation": "reduced", "solver": "gauss-newton"},
                                            {"formulation": "full", "solver": "paper"}])


@pytest.fixture(scope="module")
def serial(problem, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    run_study(load_problem(problem), out, executor=SerialExecutor())
    return (out / "results.json").read_bytes()


def test_trial_data_depends_only_on_the_trial_index(problem):
    spec = load_problem(problem)
    a = simulate_trial(spec, 4)
    b = simulate_trial(spec.with_trials(50), 4)
    c = simulate_trial(spec, 3)
    assert np.array_equal(a.calibration.q, b.calibration.q)
    assert np.array_equal(a.calibration.positions, b.calibration.positions)
    assert np.array_equal(a.validation.q, b.validation.q)
    assert not np.array_equal(a.calibration.q, c.calibration.q)


def test_serial_runs_are_bit_identical(problem, serial, tmp_path):
    run_study(load_problem(problem), tmp_path, executor=SerialExecutor())
    assert (tmp_path / "results.json").read_bytes() == serial
    assert "time" not in json.dumps(json.loads(serial)["entries"])  # wall times live in timings.json
    assert json.loads((tmp_path / "timings.json").read_text())["trials_run"] == 6


def test_processes_match_serial(problem, serial, tmp_path):
    run_study(load_problem(problem), tmp_path, executor=ProcessExecutor(2))
    assert (tmp_path / "results.json").read_bytes() == serial
    assert json.loads((tmp_path / "timings.json").read_text())["workers"] == 2


def test_dask_local_cluster_matches_serial(problem, serial, tmp_path):
    pytest.importorskip("distributed")
    ex = DaskExecutor("local", workers=2, processes=False)
    try:
        run_study(load_problem(problem), tmp_path, executor=ex)
    finally:
        ex.close()
    assert (tmp_path / "results.json").read_bytes() == serial


class InterruptAfter(SerialExecutor):
    """Serial executor that raises KeyboardInterrupt (as Ctrl-C does) after ``n`` chunks."""

    def __init__(self, n):
        self.n = n

    def map(self, fn, items, warmup=None):
        for i, item in enumerate(super().map(fn, items, warmup)):
            if i == self.n:
                raise KeyboardInterrupt
            yield item


def test_interrupt_keeps_finished_trials_and_resume_is_identical(problem, serial, tmp_path):
    spec = load_problem(problem)
    assert len(chunk_tasks([(0, t) for t in range(6)], 1)) == 3  # chunks of 2 trials
    (tmp_path / "results.json").write_text("{}")  # of an earlier run: kept until the new one finishes
    with pytest.raises(StudyInterrupted) as exc:
        run_study(spec, tmp_path, executor=InterruptAfter(2))
    assert (exc.value.done, exc.value.total) == (4, 6)
    assert (tmp_path / "results.json").read_text() == "{}"  # issue 12: replaced only by a finished run
    assert len(list((tmp_path / "journal").glob("c*-t*.json"))) == 2
    _, timings = run_study(spec, tmp_path, executor=SerialExecutor(), resume=True)
    assert timings["trials_run"] == 2
    assert (tmp_path / "results.json").read_bytes() == serial


def test_more_trials_on_resume_extend_the_study(problem, tmp_path):
    spec = load_problem(problem)
    run_study(spec.with_trials(2), tmp_path, executor=SerialExecutor())
    res, timings = run_study(spec.with_trials(3), tmp_path, executor=SerialExecutor(), resume=True)
    assert timings["trials_run"] == 1 and res["trials"] == 3
    fresh, _ = run_study(spec.with_trials(3), tmp_path / "fresh", executor=SerialExecutor())
    assert res == fresh


def test_resume_refuses_another_problem(problem, tmp_path):
    run_study(load_problem(problem).with_trials(1), tmp_path, executor=SerialExecutor())
    other = write_problem(tmp_path, name="other.yaml", trials=1, seed=99)
    with pytest.raises(ProblemError, match="--resume: .* holds trials of a different problem"):
        run_study(load_problem(other), tmp_path, executor=SerialExecutor(), resume=True)


def _square(x):
    return x * x


@pytest.mark.parametrize("make", [SerialExecutor, lambda: ProcessExecutor(2)])
def test_an_executor_maps_any_picklable_callable(make):
    import functools

    ex = make()
    try:
        out = dict(ex.map(functools.partial(pow, 2), range(5)))
        assert out == {k: 2 ** k for k in range(5)}
        assert sorted(ex.map(_square, [3, 1, 2])) == [(1, 1), (2, 4), (3, 9)]
    finally:
        ex.close()


def test_the_executors_import_nothing_from_the_runner():
    import ast
    from pathlib import Path

    import optcal.study.dask_executor as dask_executor
    import optcal.study.executors as executors

    for module in (executors, dask_executor):
        tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
        imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module}
        assert not {m for m in imported if m.endswith("runner")}, module.__name__
