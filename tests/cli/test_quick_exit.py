"""The console script ends without the interpreter's teardown (optcal.cli._quick_exit) and keeps
what a normal exit gives: the exit status, every byte of stdout and stderr, the atexit handlers."""
from __future__ import annotations

import json
import os
import subprocess
import sys

from tests.conftest import ROBOTS

SCRIPT = ("import atexit, sys\n"
          "marker = sys.argv.pop(1)\n"
          "atexit.register(lambda: open(marker, 'w').write('ran'))\n"
          "from optcal.cli import run_main\n"
          "run_main()\n")


def _run(tmp_path, *args, env=None):
    marker = tmp_path / "atexit.txt"
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(marker), *map(str, args)], capture_output=True,
                          text=True, timeout=120, env={**os.environ, **(env or {})})
    return done, marker


def test_exit_status_output_and_atexit_handlers_stay(tmp_path):
    done, marker = _run(tmp_path, "info", ROBOTS / "zhang2022_6r.yaml", "--json")
    assert done.returncode == 0 and json.loads(done.stdout)["robot"] == "zhang2022-6r" and marker.read_text() == "ran"
    bad, marker = _run(tmp_path, "info", tmp_path / "missing.yaml")
    assert bad.returncode == 2 and bad.stderr.strip().startswith("optcal: error:") and marker.read_text() == "ran"


def test_quick_exit_skips_the_teardown_only_when_nothing_else_runs(tmp_path, monkeypatch):
    from optcal import cli

    calls = []
    monkeypatch.setattr(cli.os, "_exit", lambda code: calls.append(code))
    monkeypatch.setattr(cli.atexit, "_run_exitfuncs", lambda: calls.append("atexit"))
    cli._quick_exit(3)
    assert calls == ["atexit", 3]
    calls.clear()
    monkeypatch.setenv("OPTCAL_DEBUG", "1")
    cli._quick_exit(0)
    monkeypatch.delenv("OPTCAL_DEBUG")
    import threading

    stop = threading.Event()
    worker = threading.Thread(target=stop.wait)
    worker.start()
    try:
        cli._quick_exit(0)  # a running non-daemon thread: Python's normal exit waits for it
    finally:
        stop.set()
        worker.join()
    assert calls == []


def test_the_command_runs_with_the_collector_on_and_the_start_up_frozen(tmp_path):
    """run_main keeps the garbage collector off while the command's modules load, and turns it on
    (the loaded objects frozen) before the command runs; main() called from Python leaves it alone."""
    probe = ("import gc, sys\n"
             "import optcal.cli.info as info\n"
             "run = info.run\n"
             "def seen(args):\n"
             "    print('collector', gc.isenabled(), gc.get_freeze_count() > 0, file=sys.stderr)\n"
             "    return run(args)\n"
             "info.run = seen\n"
             "from optcal.cli import run_main\n"
             "run_main()\n")
    done = subprocess.run([sys.executable, "-c", probe, "info", str(ROBOTS / "zhang2022_6r.yaml")], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0 and "collector True True" in done.stderr, done.stderr
    import gc

    from optcal.cli import main

    frozen = gc.get_freeze_count()
    assert main(["info", str(ROBOTS / "zhang2022_6r.yaml"), "--json"]) == 0
    assert gc.isenabled() and gc.get_freeze_count() == frozen
