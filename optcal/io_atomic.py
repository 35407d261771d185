"""Atomic output: write to a temporary file in the target folder, then rename over the target.

A reader never sees a half-written file, and an interrupted write leaves the old file alone.
Only regular files are written: an output that is a folder, a symbolic link, a FIFO, a device
or a socket is refused (:func:`check_output`), as is an output that is one of the command's
own input files (same resolved path, or the same file through another name: ``os.path.samefile``).
A failing write (disk full, read-only folder, no permission) is an :class:`~optcal.errors.EnvError`
naming the path (exit status 1), not an internal error.
"""
from __future__ import annotations

import json
import os
import stat
import tempfile
from pathlib import Path

from .errors import EnvError, OptcalError
from .jsonable import to_jsonable

PROBE_BYTES = 4096
"""Bytes written (and removed) by :func:`probe_writable`."""


def _lstat(path):
    try:
        return os.lstat(path)
    except FileNotFoundError:
        return None
    except NotADirectoryError:
        raise OptcalError(f"output '{path}': a parent of it is a file, not a folder") from None
    except OSError as exc:
        raise EnvError(f"cannot use output '{path}' ({exc.strerror})") from None


def _check_kind(path, *, folder: bool) -> None:
    st = _lstat(path)
    if st is None:
        return
    mode = st.st_mode
    if stat.S_ISLNK(mode):
        if folder and Path(path).is_dir():
            return  # a symlinked output folder: files are written inside it, the link stays
        raise OptcalError(f"output '{path}': is a symbolic link; give the file it points to, or "
                          f"another name (optcal replaces regular files only)")
    if stat.S_ISDIR(mode):
        if not folder:
            raise OptcalError(f"output '{path}': is a folder, expected a file name")
    elif not stat.S_ISREG(mode):
        raise OptcalError(f"output '{path}': not a regular file (a FIFO, device or socket); "
                          f"optcal writes regular files only")
    elif folder:
        raise OptcalError(f"output folder '{path}': exists and is not a folder")


def same_file(a, b) -> bool:
    """``a`` and ``b`` name one file: the same resolved path (existing or not, so also two
    spellings of one new output), or both exist and are hard links (same st_dev and st_ino)."""
    try:
        return os.path.realpath(a) == os.path.realpath(b) or os.path.samefile(a, b)
    except OSError:  # one of them does not exist: writing ``a`` cannot destroy ``b``
        return False


def check_output(path, inputs=(), *, folder: bool = False) -> None:
    """Raise :class:`OptcalError` when ``path`` cannot be this command's output.

    Called before any work, so a wrong ``-o`` fails at once, not after a solve.

    Parameters
    ----------
    path : str or Path
        The output file (or, with ``folder=True``, the output folder).
    inputs : iterable of str or Path
        The command's input files; the output must be none of them.
    folder : bool
        ``path`` is a folder that will hold the outputs (``optcal run -o``).
    """
    text = str(path)
    what = "output folder" if folder else "output"
    if not text.strip():
        raise OptcalError(f"{what} '{text}': empty name")
    if not folder and text.endswith(("/", os.sep)):
        raise OptcalError(f"output '{text}': ends with '/', so it names a folder; expected a file name")
    _check_kind(path, folder=folder)
    parent = Path(path).parent
    if parent.exists() and not parent.is_dir():
        raise OptcalError(f"{what} '{text}': its parent '{parent}' is not a folder")
    for inp in inputs:
        if inp is not None and str(inp) and same_file(path, inp):
            raise OptcalError(f"{what} '{text}': is also the input '{inp}' of this command; "
                              f"choose another output name (the input would be overwritten)")


def check_command_output(args, *, folder: bool = False) -> None:
    """The output checks of a parsed command line, before any work.

    The outputs are the options named by ``args._outputs`` (default ``("output",)``; a command
    with more, e.g. a residual file, declares them with ``parser.set_defaults(_outputs=(...))``);
    the inputs are the options named by ``args._inputs`` (``set_defaults(_inputs=(...))``;
    default: every other string option). Each output is checked against the inputs and the
    other outputs (:func:`check_output`), then its folder is probed (:func:`probe_writable`).
    ``folder=True``: ``args.output`` is a folder (``optcal run``).
    """
    names = getattr(args, "_outputs", ("output",))
    outputs = [(n, getattr(args, n, None)) for n in names if getattr(args, n, None) is not None]
    declared = getattr(args, "_inputs", None)
    inputs = [v for k, v in vars(args).items() if isinstance(v, str) and k not in names
              and (declared is None or k in declared)]
    for k, (name, path) in enumerate(outputs):
        others = [p for _, p in outputs[:k]]
        check_output(path, inputs, folder=folder and name == "output")
        if any(same_file(path, p) for p in others):
            raise OptcalError(f"output '{path}': named twice; give each output its own name")
        probe_writable(path, folder=folder and name == "output")


def probe_writable(path, *, folder: bool = False) -> None:
    """Before the long work: write and remove a small file where ``path`` will be written.

    Probes the nearest existing folder of ``path`` (``path`` itself with ``folder=True``), so a
    read-only or full disk is reported before a solve, not after it.

    Raises
    ------
    EnvError
        ``cannot write in '<folder>' (<reason>)``.
    """
    target = Path(path) if folder else Path(path).parent
    target = Path(os.path.abspath(target))
    while not target.exists() and target != target.parent:
        target = target.parent
    try:
        fd, tmp = tempfile.mkstemp(prefix=".optcal-probe-", dir=target)
    except OSError as exc:
        raise EnvError(f"cannot write in '{target}' ({exc.strerror})") from None
    try:
        os.write(fd, b"\0" * PROBE_BYTES)
        os.fsync(fd)
    except OSError as exc:
        raise EnvError(f"cannot write in '{target}' ({exc.strerror})") from None
    finally:
        os.close(fd)
        try:
            os.unlink(tmp)
        except OSError:
            pass


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes_atomic(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (creates parent folders).

    The file gets the permissions a plain ``open(path, 'w')`` would give (``0o666 & ~umask``),
    not the private mode of the temporary file.

    Raises
    ------
    OptcalError
        ``path`` is a folder, symbolic link, FIFO, device or socket (checked again here).
    EnvError
        The write failed (disk full, read-only folder, no permission).
    """
    path = Path(path)
    _check_kind(path, folder=False)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except FileExistsError:
        raise OptcalError(f"output '{path}': its parent '{path.parent}' is not a folder") from None
    except OSError as exc:
        raise EnvError(f"cannot write '{path}' ({exc.strerror})") from None
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise EnvError(f"cannot write '{path}' ({exc.strerror or type(exc).__name__})") from None
        raise


def write_text_atomic(path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path, obj, **kwargs) -> None:
    """Write ``obj`` as JSON (sorted keys, 2-space indent, strict) atomically.

    Non-finite floats are written as ``null`` (optcal's convention for "not a finite number"),
    so writing never fails after the work is done; the study runner rejects non-finite results
    at the trial that makes them.
    """
    try:
        text = json.dumps(obj, indent=2, sort_keys=True, allow_nan=False, **kwargs)
    except ValueError:
        text = json.dumps(to_jsonable(obj), indent=2, sort_keys=True, allow_nan=False, **kwargs)
    write_text_atomic(path, text + "\n")
