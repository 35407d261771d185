"""The vectorized reader of measurement CSV files, for the common all-numeric case.

:func:`read_numeric_table` parses a CSV whose header is plain (no quotes, no duplicate or empty
names) and whose data rows hold only decimal numbers (characters ``0-9 + - . e E``, commas,
spaces, tabs, ``\\n`` / ``\\r\\n`` line ends) with :func:`numpy.loadtxt`, and returns ``None`` as
soon as anything differs from what the strict row-by-row validator of
:mod:`optcal.data.csv_io` would accept without a message: another character anywhere in the data
(text columns, quotes, ``nan``, ``inf``, hexadecimal or ``1_000`` forms), a row of another length,
a blank line (skipped by ``loadtxt``, refused by the validator), a value that is not finite. The
caller then runs the validator, which reads the file again and names the bad row and column, so
messages are exactly those of the row-by-row path. Accepted values are parsed to the same
doubles as Python's ``float`` (both correctly rounded).
"""
from __future__ import annotations

import csv
import io

import numpy as np

from ..io_read import read_bytes

NUMERIC_BYTES = b"0123456789+-.eE, \t\n"


def read_numeric_table(path, kind: str):
    """``(header, values)`` of an all-numeric CSV, or ``None`` (see the module docstring).

    Parameters
    ----------
    path : str or Path
    kind : str
        File kind for messages of the reading itself (missing file, unreadable).

    Returns
    -------
    header : list of str
        Column names (stripped), in file order.
    values : ndarray, shape ``(M, len(header))``
        Every data row, all finite.
    """
    data = read_bytes(path, kind)
    if data.startswith(b"\xef\xbb\xbf"):  # a UTF-8 BOM, as read_text drops it
        data = data[3:]
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n")
        if b"\r" in data:
            return None
    first, sep, raw = data.partition(b"\n")
    if not sep or not raw or b'"' in first:
        return None
    try:
        header = [c.strip() for c in next(csv.reader([first.decode("utf-8")]))]
    except UnicodeDecodeError:
        return None
    if not all(header) or len(set(header)) != len(header):
        return None
    if raw.translate(None, NUMERIC_BYTES):  # any other character (also any non-ASCII byte)
        return None
    n_rows = raw.count(b"\n") + (0 if raw.endswith(b"\n") else 1)
    try:
        # a BytesIO shares the buffer; a StringIO of a large file costs as much as the parse itself
        values = np.loadtxt(io.BytesIO(raw), delimiter=",", comments=None, ndmin=2, dtype=float,
                            encoding="ascii")
    except ValueError:
        return None
    if values.shape != (n_rows, len(header)) or not np.isfinite(values).all():
        return None
    return header, values
