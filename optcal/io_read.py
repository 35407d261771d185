"""Reading input files with one-line errors (the counterpart of :mod:`optcal.io_atomic`).

The single reader of every input file. Only regular files are read (a FIFO, a device such as
``/dev/zero``, a socket or a folder is refused before it is opened for reading, and the file is
opened with ``O_NONBLOCK`` so a FIFO swapped in meanwhile cannot block), and never more than a
size limit (:data:`MAX_BYTES` by default; the YAML reader uses a smaller one).
"""
from __future__ import annotations

import csv
import hashlib
import io
import os
import stat

from .errors import DataError, OptcalError, where

MAX_BYTES = 256 * 2**20
"""Largest input file read (bytes, 256 MiB): about 2 million measurement rows."""


def parse_number(text: str) -> float:
    """``float(text)`` of a plain ASCII number; ValueError for the forms Python's ``float`` also
    takes and no data file means: digit separators (``'1_203.5'`` -> 1203.5) and non-ASCII digits
    (``'\u0661\u0662'`` -> 12). Callers still reject non-finite values themselves."""
    if not text.isascii() or "_" in text:
        raise ValueError(f"not a plain number: {text!r}")
    return float(text)


def _size(n: int) -> str:
    return f"{n / 2**20:g} MiB" if n >= 2**20 else f"{n} bytes"


def _check_regular(st, path, kind, err, limit) -> None:
    if stat.S_ISDIR(st.st_mode):
        raise err(f"{where(kind, path)}: is a folder, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise err(f"{where(kind, path)}: not a regular file (a FIFO, device or socket); "
                  f"optcal reads regular files only")
    if st.st_size > limit:
        raise err(f"{where(kind, path)}: {_size(st.st_size)} is larger than the {_size(limit)} "
                  f"limit of a {kind}")


def read_bytes(path, kind: str, err=DataError, limit: int = MAX_BYTES) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them.

    Raises
    ------
    err
        ``"<kind> '<path>': file not found"``, ``"... is a folder"``, ``"... not a regular file"``,
        ``"... is larger than the ... limit"`` or ``"... cannot read (<reason>)"``.
    """
    try:
        _check_regular(os.stat(path), path, kind, err, limit)
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise err(f"{where(kind, path)}: file not found") from None
    except OSError as exc:
        raise err(f"{where(kind, path)}: cannot read ({exc.strerror or exc.__class__.__name__})") from None
    with os.fdopen(fd, "rb") as fh:
        _check_regular(os.fstat(fh.fileno()), path, kind, err, limit)  # the file opened is the one checked
        try:
            data = fh.read(limit + 1)
        except OSError as exc:
            raise err(f"{where(kind, path)}: cannot read ({exc.strerror or exc.__class__.__name__})") from None
    if len(data) > limit:
        raise err(f"{where(kind, path)}: larger than the {_size(limit)} limit of a {kind}")
    return data


def file_sha256(path) -> str | None:
    """SHA-256 (hex) of the regular file ``path`` for provenance records, or None when it cannot be
    read (it is never a reason to fail a finished study)."""
    try:
        return hashlib.sha256(read_bytes(path, "file")).hexdigest()
    except OptcalError:
        return None


def read_text(path, kind: str, err=DataError, limit: int = MAX_BYTES) -> str:
    """The UTF-8 text of ``path`` (a leading BOM is dropped); see :func:`read_bytes`."""
    data = read_bytes(path, kind, err, limit)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise err(f"{where(kind, path)}: cannot read (not UTF-8 text: byte {exc.start})") from None


def read_csv_rows(path, kind: str) -> list[list[str]]:
    """All rows of a CSV file as lists of strings (DataError for unreadable or malformed files)."""
    text = read_text(path, kind)
    try:
        return list(csv.reader(io.StringIO(text)))
    except csv.Error as exc:
        raise DataError(f"{where(kind, path)}: malformed CSV ({exc})") from None
