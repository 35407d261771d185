"""Options of ``optcal run`` (:mod:`optcal.cli.run` does the work): help text and arguments,
importable without the study runner's numerics so ``optcal run --help`` starts fast."""
from __future__ import annotations

import argparse

from ..errors import ProblemError
from ..study.dask_executor import check_address
from ..study.executors import MAX_WORKERS, check_workers

HELP = "run a study file from problems/: simulate, identify, report (results.json, report.md, figures)"


def add_arguments(parser) -> None:
    parser.set_defaults(_inputs=("problem",))  # the files the output must not be (io_atomic)
    parser.add_argument("problem", help="problem (study) file (YAML)")
    parser.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="output folder")
    parser.add_argument("--workers", type=_workers, default=None, metavar="N",
                        help="local worker processes (default: os.cpu_count(), capped by the number "
                             "of trials; 1 runs in this process)")
    parser.add_argument("--dask", type=_dask_address, default=None, metavar="ADDR",
                        help="run on a Dask cluster: scheduler address (tcp://HOST:PORT), or 'local' for "
                             "a LocalCluster (with --workers workers); a run that loses every worker "
                             "ends with exit status 1, its finished trials journaled (--resume continues)")
    parser.add_argument("--trials", type=int, default=None, metavar="K", help="override the file's trials")
    parser.add_argument("--resume", action="store_true",
                        help="keep the finished trials journaled in OUTDIR and run the missing ones")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _workers(text) -> int:
    """argparse type of ``--workers`` (a usage error, exit 2, for anything but 1..MAX_WORKERS)."""
    try:
        return check_workers(int(text))
    except (ValueError, ProblemError):
        raise argparse.ArgumentTypeError(f"expected an integer between 1 and {MAX_WORKERS}, got {text!r}") from None


def _dask_address(text) -> str:
    """argparse type of ``--dask`` (usage error for anything but 'local' or HOST:PORT)."""
    try:
        return check_address(text)
    except ProblemError as exc:
        raise argparse.ArgumentTypeError(str(exc).split(": ", 1)[1]) from None
