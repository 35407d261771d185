"""The bad-input corpus (issues 7 and 12): every CLI command that reads a kind of file on every case.

Each case must give exit status 2 and exactly one stderr line that names the file and holds
the expected fragment (``tests/bad_inputs/cases.yaml``), no traceback, and no output file
created or changed.
"""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from optcal.cli import main

from ..conftest import BAD_INPUTS

HERE = BAD_INPUTS
SPEC = yaml.safe_load((HERE / "cases.yaml").read_text())
COMMAND_KIND = {"robot_locked": "robot"}
LOCKED_COMMANDS = ("analyze", "design")  # identify stops earlier, at the data rows outside [0, 0]
SENTINEL = "existing output, must not change\n"


def _cases():
    for kind, cases in SPEC["cases"].items():
        templates = SPEC["commands"][COMMAND_KIND.get(kind, kind)]
        for file, fragment in cases.items():
            for name, template in templates.items():
                if kind == "robot_locked" and name not in LOCKED_COMMANDS:
                    continue
                yield pytest.param(file, fragment, template, id=f"{name}:{file}")


def test_corpus_size():
    n_files = sum(len(c) for c in SPEC["cases"].values())
    assert n_files >= 40, n_files
    for kind, cases in SPEC["cases"].items():
        for file in cases:
            assert (HERE / file).is_file(), file


def _problem_naming(file, tmp_path, role) -> Path:
    """good/problem.yaml, rewritten to name ``file`` as its robot or its measurements' mapping."""
    doc = yaml.safe_load((HERE / "good" / "problem.yaml").read_text())
    doc["robot"] = str(HERE / ("good/robot.yaml" if role == "mapping" else file))
    if role == "mapping":
        for key in ("true_errors", "noise", "validation"):
            doc.pop(key)
        doc["calibration"] = {"measurements": {"file": str(HERE / "good" / "data.csv"), "mapping": str(HERE / file)}}
    path = tmp_path / f"problem_naming_{role}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize("file,fragment,template", list(_cases()))
def test_bad_input(tmp_path, monkeypatch, capsys, file, fragment, template):
    monkeypatch.chdir(HERE)
    out = tmp_path / "out"
    out.mkdir()
    (out / "existing").write_text(SENTINEL)
    names = {f"problem_naming_{role}": _problem_naming(file, tmp_path, role)
             for role in ("robot", "mapping") if f"{{problem_naming_{role}}}" in template}
    argv = [a.format(file=file, out=out, **names) for a in template]
    code = main(argv)
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, (code, captured.err)
    assert "Traceback" not in captured.err + captured.out
    assert len(lines) == 1, lines
    assert fragment in lines[0], lines[0]
    assert Path(file).name in lines[0], lines[0]
    assert sorted(p.name for p in out.iterdir()) == ["existing"]
    assert (out / "existing").read_text() == SENTINEL


@pytest.mark.parametrize("role", ["robot", "measurements", "poses", "mapping"])
def test_problem_files_do_not_echo_the_files_they_name(tmp_path, capsys, role):
    """A problem file naming some other file by its absolute path: the error names that file but
    never shows its first line (issue 12)."""
    secret = tmp_path / "secret.txt"
    secret.write_text("SECRET-first-line:token,abc\nSECRET-second,line\n")
    doc = yaml.safe_load((HERE / "good" / "problem.yaml").read_text())
    doc["robot"] = str(secret if role == "robot" else HERE / "good" / "robot.yaml")
    if role in ("measurements", "mapping"):
        for key in ("true_errors", "noise", "validation"):
            doc.pop(key)
        files = {"file": str(secret if role == "measurements" else HERE / "good" / "data.csv")}
        if role == "mapping":
            files["mapping"] = str(secret)
        doc["calibration"] = {"measurements": files}
    elif role == "poses":
        doc["calibration"] = {"sampler": "csv", "file": str(secret)}
    problem = tmp_path / "problem.yaml"
    problem.write_text(yaml.safe_dump(doc))
    assert main(["run", str(problem), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(secret) in err[0], err
    assert "SECRET" not in err[0], err


def _special_cases():
    for kind, templates in SPEC["commands"].items():
        for name, template in templates.items():
            # --chain takes URDF files only (by suffix): there the FIFO is named *.urdf and
            # /dev/zero, refused earlier as "not a URDF", is left to the other kinds
            for special in ("fifo",) if kind == "urdf_chain" else ("fifo", "/dev/zero"):
                yield pytest.param(template, special, ".urdf" if kind == "urdf_chain" else ".fifo",
                                   id=f"{name}:{kind}:{special}")


@pytest.mark.parametrize("template,special,suffix", list(_special_cases()))
def test_fifo_and_device_inputs_are_refused_without_blocking(tmp_path, monkeypatch, capsys, template, special,
                                                             suffix):
    """Every command, every kind of input file: a FIFO or /dev/zero is refused at once (issue 12)."""
    import os
    import signal

    monkeypatch.chdir(HERE)
    out = tmp_path / "out"
    out.mkdir()
    file = special
    if special == "fifo":
        file = str(tmp_path / f"input{suffix}")
        os.mkfifo(file)
    names = {f"problem_naming_{role}": _problem_naming(file, tmp_path, role)
             for role in ("robot", "mapping") if f"{{problem_naming_{role}}}" in template}

    def blocked(signum, frame):
        raise TimeoutError(f"blocked on {file}")

    previous = signal.signal(signal.SIGALRM, blocked)
    signal.alarm(30)
    try:
        code = main([a.format(file=file, out=out, **names) for a in template])
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert "not a regular file" in err[0] and Path(file).name in err[0], err
    assert list(out.iterdir()) == []
