"""Output safety (issue 12): no command overwrites its input or replaces a link, FIFO, device or
folder; disk faults are one line naming the path, exit status 1, before the long work."""
from __future__ import annotations

import errno
import os
import shutil
from pathlib import Path

import pytest

from optcal.cli import main

from ..conftest import GOOD, ROBOTS

HERE = GOOD
UR10E = ROBOTS / "ur10e.yaml"

# command -> (argv before -o, the input files of the command by name)
COMMANDS = {
    "identify": (["identify", "{robot}", "{data}"], ("robot", "data")),
    "design": (["design", "{robot}", "--count", "8", "--poses", "{poses}"], ("robot", "poses")),
    "export-urdf": (["export-urdf", "{robot}"], ("robot",)),
    "ur-import": (["ur-import", "{conf}", "--nominal", "{nominal}"], ("conf", "nominal")),
}


@pytest.fixture
def inputs(tmp_path):
    files = {"robot": tmp_path / "robot.yaml", "data": tmp_path / "data.csv", "conf": tmp_path / "ur.conf",
             "nominal": tmp_path / "ur10e.yaml", "poses": tmp_path / "poses.csv"}
    shutil.copy(HERE / "robot.yaml", files["robot"])
    shutil.copy(HERE / "data.csv", files["data"])
    shutil.copy(HERE / "ur.conf", files["conf"])
    shutil.copy(UR10E, files["nominal"])
    rows = (HERE / "data.csv").read_text().splitlines()
    files["poses"].write_text("\n".join(",".join(r.split(",")[:6]) for r in rows) + "\n")
    return files


def _run(capsys, name, files, output):
    argv, _ = COMMANDS[name]
    code = main([a.format(**files) for a in argv] + ["-o", str(output)])
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


def _snapshot(files):
    return {k: p.read_bytes() for k, p in files.items()}


@pytest.mark.parametrize("name", list(COMMANDS))
def test_output_naming_an_input_is_refused(tmp_path, capsys, inputs, name):
    before = _snapshot(inputs)
    for role in COMMANDS[name][1]:
        hard = tmp_path / f"hardlink-of-{role}"
        os.link(inputs[role], hard)
        relative = os.path.relpath(inputs[role])  # another spelling of the same path
        for output in (inputs[role], hard, relative):
            code, err = _run(capsys, name, inputs, output)
            assert code == 2 and len(err) == 1, (output, err)
            assert "is also the input" in err[0] and str(output) in err[0], err
    assert _snapshot(inputs) == before


@pytest.mark.parametrize("name", list(COMMANDS))
def test_output_that_is_not_a_regular_file_is_refused(tmp_path, capsys, inputs, name):
    target = tmp_path / "target.yaml"
    target.write_text("keep\n")
    link = tmp_path / "link.yaml"
    link.symlink_to(target)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    cases = {link: "is a symbolic link", fifo: "not a regular file", Path("/dev/null"): "not a regular file",
             tmp_path: "is a folder", "": "empty name", f"{tmp_path}/newdir/": "ends with '/'"}
    for output, fragment in cases.items():
        code, err = _run(capsys, name, inputs, output)
        assert code == 2 and len(err) == 1 and fragment in err[0], (output, err)
    assert link.is_symlink() and target.read_text() == "keep\n"
    assert fifo.is_fifo() and not (tmp_path / "newdir").exists()


def test_output_in_a_new_folder_is_written(tmp_path, capsys, inputs):
    out = tmp_path / "new" / "calibrated.yaml"
    code, err = _run(capsys, "export-urdf", inputs, out)
    assert code == 0 and out.is_file() and not err


@pytest.mark.parametrize("name", list(COMMANDS))
def test_disk_full_is_one_line_naming_the_path_exit_1(tmp_path, capsys, monkeypatch, inputs, name):
    """ENOSPC at the final write: one line naming the output, exit 1, no file, no temporary left."""
    import optcal.io_atomic as io_atomic

    out = tmp_path / "out" / "result.file"
    out.parent.mkdir()
    real_replace = os.replace

    def full(src, dst):
        if Path(dst) == out:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_replace(src, dst)

    monkeypatch.setattr(io_atomic.os, "replace", full)
    code, err = _run(capsys, name, inputs, out)
    assert code == 1 and len(err) == 1, err
    assert f"cannot write '{out}'" in err[0] and "No space left on device" in err[0]
    assert "internal error" not in err[0]
    assert list(out.parent.iterdir()) == []


@pytest.mark.parametrize("name", list(COMMANDS) + ["run"])
def test_read_only_folder_is_found_before_the_work(tmp_path, capsys, monkeypatch, inputs, name):
    """The writability probe (before the command runs) fails on a read-only file system."""
    import optcal.io_atomic as io_atomic

    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(io_atomic.tempfile, "mkstemp", read_only)
    if name == "run":
        code = main(["run", str(HERE / "problem.yaml"), "-o", str(tmp_path / "study"), "--quiet"])
        err = capsys.readouterr().err.strip().splitlines()
    else:
        code, err = _run(capsys, name, inputs, tmp_path / "out.file")
    assert code == 1 and len(err) == 1 and f"cannot write in '{tmp_path}'" in err[0], err
    assert "Read-only file system" in err[0] and "internal error" not in err[0]
    assert not (tmp_path / "study").exists() and not (tmp_path / "out.file").exists()


def test_commands_can_declare_more_outputs(tmp_path, inputs):
    """A second output option (declared with set_defaults(_outputs=...)) gets the same checks."""
    import argparse

    from optcal.errors import OptcalError
    from optcal.io_atomic import check_command_output

    def args(**kw):
        return argparse.Namespace(robot=str(inputs["robot"]), _outputs=("output", "residuals"), **kw)

    check_command_output(args(output=str(tmp_path / "a.yaml"), residuals=str(tmp_path / "r.csv")))
    with pytest.raises(OptcalError, match="is also the input"):
        check_command_output(args(output=str(tmp_path / "a.yaml"), residuals=str(inputs["robot"])))
    with pytest.raises(OptcalError, match="named twice"):
        check_command_output(args(output=str(tmp_path / "a.yaml"), residuals=str(tmp_path / "a.yaml")))


def test_json_writing_never_fails_on_non_finite_values(tmp_path):
    import json
    import math

    from optcal.io_atomic import write_json_atomic

    path = tmp_path / "r.json"
    write_json_atomic(path, {"a": math.inf, "b": [1.0, -math.inf, math.nan], "c": {"d": 2.5}})
    assert json.loads(path.read_text()) == {"a": None, "b": [1.0, None, None], "c": {"d": 2.5}}


def test_options_that_are_not_files_are_not_inputs(tmp_path, capsys, inputs, monkeypatch):
    """An output named like a word option (``--measure position``) is no 'input' clash."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "position").write_text("an old output\n")
    code = main(["identify", str(inputs["robot"]), str(inputs["data"]), "--measure", "position", "-o", "position"])
    assert code == 0, capsys.readouterr().err
    assert (tmp_path / "position").read_text().startswith("# calibrated by optcal identify")


@pytest.mark.parametrize("name", ["identify", "ur-import"])
def test_ur_kinematics_output_naming_an_input_or_the_output_is_refused(tmp_path, capsys, inputs, name):
    """``--ur-kinematics`` is a second output: refused before any work when it is an input or ``-o``."""
    before = _snapshot(inputs)
    out = tmp_path / "calibrated.yaml"
    argv, roles = COMMANDS[name]
    argv = [a.format(**inputs) for a in argv] + ["-o", str(out)]
    for target, fragment in [(inputs[r], "is also the input") for r in roles] + [(out, "named twice")]:
        code = main(argv + ["--ur-kinematics", str(target)])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and fragment in err[0] and str(target) in err[0], err
    assert _snapshot(inputs) == before and not out.exists()


def test_write_into_refuses_a_hard_link_of_the_original(tmp_path):
    """The library call (no command-line check before it) compares files, not only resolved paths."""
    from optcal.cli.export_urdf import write_into
    from optcal.errors import DataError

    original = tmp_path / "robot.urdf"
    original.write_text("<robot name='r'/>\n")
    os.link(original, tmp_path / "link.urdf")
    with pytest.raises(DataError, match="is the original URDF"):
        write_into(None, original, tmp_path / "link.urdf")
    assert original.read_text() == "<robot name='r'/>\n"


def test_convert_output_named_like_its_to_word_is_no_input_clash(tmp_path, capsys, inputs, monkeypatch):
    """``--to urdf -o urdf`` over an old output is written; ``-o`` naming the robot file is refused."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "urdf").write_text("an old output\n")
    code = main(["convert", str(inputs["robot"]), "--to", "urdf", "-o", "urdf"])
    assert code == 0, capsys.readouterr().err
    assert "convention: urdf" in (tmp_path / "urdf").read_text()
    before = inputs["robot"].read_bytes()
    code = main(["convert", str(inputs["robot"]), "--to", "urdf", "-o", str(inputs["robot"])])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "is also the input" in err[0], err
    assert inputs["robot"].read_bytes() == before


def test_compensate_output_naming_an_input_is_refused(tmp_path, capsys, inputs):
    """The commands file is none of the three inputs nor the mapping (same path or a hard link)."""
    before = _snapshot(inputs)
    os.link(inputs["data"], tmp_path / "targets-link.csv")
    argv = ["compensate", str(inputs["robot"]), str(inputs["robot"]), str(inputs["data"])]
    for output in (inputs["data"], inputs["robot"], tmp_path / "targets-link.csv"):
        code = main(argv + ["-o", str(output)])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and "is also the input" in err[0], (output, err)
    assert _snapshot(inputs) == before
    out = tmp_path / "commands.csv"
    assert main(argv + ["-o", str(out)]) == 0, capsys.readouterr().err
    assert out.read_text().startswith("q1,")
