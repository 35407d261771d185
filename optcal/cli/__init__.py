"""Command line: ``optcal <command> ...``. The only place that prints or exits.

Each command is a :class:`Command` of :data:`COMMANDS`: an *options* module with ``HELP`` and
``add_arguments(parser)`` and a *work* module with ``run(args) -> int`` (the same module unless
the work loads numerics the options do not need). Bad input (:class:`~optcal.errors.OptcalError`)
exits with status 2 and one line on stderr; internal faults exit 1 (set ``OPTCAL_DEBUG=1`` for
the traceback).

Start-up (one mechanism with the lazy package attributes of :mod:`optcal.lazy`): ``optcal
--help`` reads the commands' help texts from their sources (no command is imported),
``optcal CMD --help`` imports CMD's options module only, and the work module is imported when
CMD runs. A command whose work needs CasADi or scipy keeps its options in ``<cmd>_args.py``
(``run``, ``ur-import``, ``identify``, ``analyze``, ``design``, ``compensate``; shared
argument groups in :mod:`optcal.cli.arguments`) so its ``--help`` loads neither. ``--threads N`` (default
``$OPTCAL_THREADS``, else 1) limits BLAS/OpenMP threads per process (:mod:`optcal.threads`).
"""
from __future__ import annotations

import argparse
import ast
import atexit
import gc
import importlib
import importlib.util
import os
import sys
import threading
import warnings
from typing import TYPE_CHECKING, Callable

from .. import __version__
from ..errors import EnvError, OptcalError, OptcalNotice, OptcalWarning
from ..interrupts import exit_status, ignore_further, terminate_like_interrupt
from ..io_atomic import check_command_output
from ..threads import limit_threads, parse_threads
from ..streams import GuardedStdout, OutputRollback, tolerant_streams

if TYPE_CHECKING:  # every module of COMMANDS, for editors and type checkers (at run time: when a command runs;
    # tests/cli/test_startup_imports.py checks that this list and COMMANDS agree)
    from . import (accuracy, accuracy_args, analyze, analyze_args, compensate, compensate_args, convert, design,
                   design_args, export_urdf, identify, identify_args, info, run, run_args, ur_import, ur_import_args)


FINISHED = (0, 3)
"""Exit statuses of a command that ran to its end: its outputs stay (3 is identify's "not
trustworthy", whose calibrated file exists only when ``--keep-best`` asked for it)."""


class Command:
    """One command's modules (dotted paths, imported when needed).

    Attributes
    ----------
    options : str
        Module with ``HELP`` (a string literal) and ``add_arguments(parser)``.
    work : str
        Module with ``run(args) -> int`` (default: the options module).
    """

    __slots__ = ("options", "work")

    def __init__(self, options: str, work: str | None = None):
        self.options = options
        self.work = work or options

    def run_function(self) -> Callable[[argparse.Namespace], int]:
        """The command's ``run`` (imports the work module)."""
        return importlib.import_module(self.work).run


COMMANDS = {
    "info": Command("optcal.cli.info"),
    "analyze": Command("optcal.cli.analyze_args", "optcal.cli.analyze"),
    "identify": Command("optcal.cli.identify_args", "optcal.cli.identify"),
    "run": Command("optcal.cli.run_args", "optcal.cli.run"),
    "design": Command("optcal.cli.design_args", "optcal.cli.design"),
    "ur-import": Command("optcal.cli.ur_import_args", "optcal.cli.ur_import"),
    "export-urdf": Command("optcal.cli.export_urdf"),
    "compensate": Command("optcal.cli.compensate_args", "optcal.cli.compensate"),
    "convert": Command("optcal.cli.convert"),
    "accuracy": Command("optcal.cli.accuracy_args", "optcal.cli.accuracy"),
}


def _load_options():
    return {name: importlib.import_module(cmd.options) for name, cmd in COMMANDS.items()}


def _help_text(modname: str) -> str:
    """A command module's ``HELP`` string, read from its source (the module is not imported, so
    ``optcal --help`` loads neither numpy nor CasADi)."""
    spec = importlib.util.find_spec(modname)
    if spec is None or spec.origin is None:
        raise ModuleNotFoundError(modname)
    with open(spec.origin, encoding="utf-8") as f:
        tree = ast.parse(f.read())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "HELP" for t in node.targets):
            return ast.literal_eval(node.value)
    return ""


def _leading(argv) -> tuple[str | None, str | None]:
    """``(word, threads)``: the first word of ``argv`` that is not an option or ``--threads``' value,
    and the ``--threads`` value given before it (None when absent)."""
    it = iter(argv)
    value = None
    for word in it:
        if word == "--threads":
            value = next(it, None)
        elif not word.startswith("-"):
            return word, value
    return None, value


def _early_threads(argv) -> None:
    """Set the BLAS thread limit (``--threads``, else ``$OPTCAL_THREADS``, else 1) before any BLAS
    library loads; a bad value is left for the parser to report."""
    value = _leading(argv)[1]
    try:
        limit_threads(None if value is None else parse_threads(value, "--threads"))
    except ValueError:
        pass


def _command_in(argv) -> str | None:
    """The command named in ``argv`` (the first word that is not an option or its value)."""
    word = _leading(argv)[0]
    return word if word in COMMANDS else None


class _OneLineParser(argparse.ArgumentParser):
    """argparse with one-line errors (docs/spec.md section 4): no usage block, exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser(mods=None) -> argparse.ArgumentParser:
    """The argument parser. ``mods`` maps command names to their imported options modules
    (default: all); the other commands are listed with their help text only. The parsed
    ``args.command`` names the command; :meth:`Command.run_function` gives its ``run``."""
    mods = _load_options() if mods is None else mods
    parser = _OneLineParser(prog="optcal", description="Robot kinematic calibration as an optimization model.")
    parser.add_argument("--version", action="version", version=f"optcal {__version__}")
    parser.add_argument("--threads", default=None, metavar="N",
                        help="BLAS/OpenMP threads per process (default: $OPTCAL_THREADS, else 1)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_OneLineParser)
    sub.required = True
    for name, cmd in COMMANDS.items():
        mod = mods.get(name)
        # a command that runs shows no list of commands: the others' help is read for --help only
        text = mod.HELP if mod is not None else "" if mods else _help_text(cmd.options)
        p = sub.add_parser(name, help=text, description=text)
        if mod is not None:
            mod.add_arguments(p)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    prefix = ("note: " if issubclass(category, OptcalNotice) else "warning: " if issubclass(category, OptcalWarning)
              else f"warning ({category.__name__}): ")
    print(prefix + str(message).splitlines()[0], file=sys.stderr)


def _output_files(args) -> list:
    """The output files of a parsed command line (``args._outputs``; not ``run``'s folder)."""
    if args.command == "run":
        return []
    return [getattr(args, n) for n in getattr(args, "_outputs", ("output",)) if getattr(args, n, None) is not None]


def main(argv=None) -> int:
    """Entry point of the ``optcal`` console script."""
    argv = sys.argv[1:] if argv is None else list(argv)
    tolerant_streams()  # a non-UTF-8 terminal gets escapes, not a UnicodeEncodeError
    name = _command_in(argv)
    _early_threads(argv)  # before the command's modules load numpy: no threadpoolctl needed
    parser = build_parser({name: importlib.import_module(COMMANDS[name].options)} if name else {})
    args = parser.parse_args(argv)
    warnings.showwarning = _show_warning
    terminate_like_interrupt()  # SIGTERM unwinds like Ctrl-C: temporary files and folders removed
    try:
        limit_threads(None if args.threads is None else parse_threads(args.threads, "--threads"))
    except ValueError as exc:
        parser.error(str(exc))
    stdout, sys.stdout = sys.stdout, GuardedStdout(sys.stdout)
    rollbacks: list[OutputRollback] = []
    try:
        code = _run_command(args, rollbacks)
        for rollback in rollbacks if code in FINISHED else ():
            rollback.keep()
        return code
    finally:
        for rollback in rollbacks:
            rollback.restore()  # nothing left after keep(); else every output as it was before
        sys.stdout = stdout


def _run_command(args, rollbacks: list) -> int:
    """Run the parsed command; its exit status (one line on stderr for every failure). The
    :class:`~optcal.streams.OutputRollback` of its outputs is appended to ``rollbacks``."""
    try:
        check_command_output(args, folder=args.command == "run")  # before any work; run's -o is a folder
        rollbacks.append(OutputRollback(_output_files(args)))
        run = COMMANDS[args.command].run_function()
        _end_start_up()
        code = int(run(args) or 0)
        sys.stdout.flush()  # a full stdout fails here, not silently at exit
        return code
    except OptcalError as exc:
        print(f"optcal: error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}", file=sys.stderr)
        return 2
    except EnvError as exc:  # disk full, read-only folder, stdout unwritable: one line naming the path
        print(f"optcal: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        ignore_further()
        print("optcal: interrupted", file=sys.stderr)
        return exit_status(exc)
    except BrokenPipeError:
        return 1
    except Exception as exc:  # internal fault: one line, exit 1
        if os.environ.get("OPTCAL_DEBUG"):
            raise
        print(f"optcal: internal error: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''} "
              f"(set OPTCAL_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1


def _quick_exit(code: int) -> None:
    """End the process with ``code`` without tearing the interpreter down (freeing every module and
    CasADi object takes 20-90 ms, a third of a command's own time): the streams are flushed and the
    ``atexit`` handlers run as at a normal exit, then ``os._exit``. Only when nothing else runs (no
    other non-daemon thread, no child process of ``multiprocessing``) and the streams flush;
    otherwise (and for ``$OPTCAL_DEBUG``) the normal exit."""
    if os.environ.get("OPTCAL_DEBUG"):
        return
    if any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread()):
        return
    mp = sys.modules.get("multiprocessing")
    if mp is not None and mp.active_children():
        return
    try:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                stream.flush()
    except (OSError, ValueError):
        return  # e.g. a closed pipe: Python's own exit reports it
    atexit._run_exitfuncs()
    try:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                stream.flush()
    except (OSError, ValueError):
        code = code or 1
    os._exit(code)


_START_UP: list = []
"""Not empty while :func:`run_main` keeps the garbage collector off (:func:`_end_start_up`)."""


def _end_start_up() -> None:
    """The command's modules are loaded: collection back on, after :func:`run_main` kept it off
    while they loaded (numpy, CasADi and optcal's modules make some 70 collections, 4-5 % of
    ``optcal identify``); what they hold is frozen (``gc.freeze``: module-level objects live as
    long as the process, later collections do not scan them). Nothing for ``main`` called from
    Python, which leaves the collector alone."""
    if _START_UP:
        _START_UP.clear()
        gc.freeze()
        gc.enable()


def run_main():  # pragma: no cover - console script shim (tests/cli/test_quick_exit.py runs it)
    if gc.isenabled():  # no collection while the command's modules load (_end_start_up)
        gc.disable()
        _START_UP.append(True)
    code = main()
    _quick_exit(code)
    sys.exit(code)
