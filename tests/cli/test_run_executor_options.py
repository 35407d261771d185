"""Bad executor options of ``optcal run`` are usage errors: exit 2, one line, nothing written."""
from __future__ import annotations


import pytest

from optcal.cli import main

from ..conftest import PROBLEMS

PROBLEM = PROBLEMS / "zhang2022_noise.yaml"


@pytest.mark.parametrize("args, message", [
    (["--dask", "garbage"], "argument --dask: expected 'local' or a scheduler address"),
    (["--dask", "tcp://host:99999"], "argument --dask"),
    (["--dask", "tcp://"], "argument --dask"),
    (["--workers", "0"], "argument --workers: expected an integer between 1 and"),
    (["--workers", "0", "--dask", "local"], "argument --workers"),
    (["--workers", "-3"], "argument --workers"),
    (["--workers", "1e9"], "argument --workers"),
    (["--workers", "100000"], "argument --workers"),
])
def test_bad_executor_options(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        main(["run", str(PROBLEM), "-o", str(tmp_path / "out"), *args])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", ["0", "x", "-1"])
def test_bad_thread_counts(tmp_path, capsys, value):
    with pytest.raises(SystemExit) as exc:
        main(["--threads", value, "info", "missing.yaml"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--threads" in err[0]


def test_good_addresses_are_kept():
    from optcal.study.dask_executor import check_address

    for a in ("local", "tcp://127.0.0.1:8786", "scheduler:8786", "tls://[::1]:8786"):
        assert check_address(a) == a
