"""Batched chunks (optcal.study.batch) report a simulation whose measurements overflow as
run_trial does: the problem file's field 'noise' and the trial, not the measurement set's DataError."""
from __future__ import annotations

import pytest

from optcal.errors import DataError, ProblemError
from optcal.study import trial
from optcal.study.batch import batched_entries
from optcal.study.runner import run_chunk, run_trial

from .test_batch import _problem


def test_overflowing_simulation_in_a_batched_chunk_names_the_noise_field(tmp_path, monkeypatch):
    spec = _problem(tmp_path)
    assert batched_entries(spec)
    real = trial.simulate_trial

    def overflow(spec, t, case=None):
        if t == 4:
            raise DataError("measurement set 'simulated', field 'positions': non-finite values")
        return real(spec, t, case)

    monkeypatch.setattr(trial, "simulate_trial", overflow)
    message = r"problem file .*, field 'noise': the simulated measurements .* are not finite in trial 4 \(case base\)"
    with pytest.raises(ProblemError, match=message):
        run_trial(spec, 0, 4)
    with pytest.raises(ProblemError, match=message):
        run_chunk(spec, [(0, t) for t in range(2, 7)])
