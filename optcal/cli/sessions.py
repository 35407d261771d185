"""``optcal identify ROBOT A.csv B.csv ... --sessions [--base] [--tool] -o CAL``: one robot, one
measurement frame (base) and, with ``--tool``, one tool frame per file.

The files become a campaign of one ``position`` (or, with ``--measure pose``, ``pose``) block
per file, each its own session named after the file's stem (characters other than letters,
digits and ``_`` become ``_``; a repeated stem gets ``_2``, ``_3``), and run the campaign's code
path (:func:`optcal.cli.campaign.run_identify`, :mod:`optcal.measures.sessions`). Each file is
read like ``identify``'s ``DATA.csv`` (docs/spec.md section 3, joint limits checked); ``--mapping`` is
one column mapping for every file or a comma-separated list of one per file, ``--joint-side`` likewise
(``motor`` or ``link``: which encoders the file's joint angles come from, docs/sessions.md). Rows are weighted
by ``1/--sigma-position`` (default 1) and rotation rows by ``1/--sigma-rotation`` (default: the
noise ratio estimated from the residuals, as for one file: :mod:`optcal.cli.session_weights`).
``--sessions`` implies ``--base``.
The calibrated file holds the robot and the first session's frames; JSON ``sessions`` holds
every session's frames, residuals and frame change.
"""
from __future__ import annotations

import re
from pathlib import Path

from ..checks import option
from ..data import load_mapping, read_measurements_csv
from ..errors import ProblemError, where
from ..io_atomic import check_output
from ..measurement_types.position import block_from_measurements
from ..measurement_types.registry import measure_type
from ..measures.campaign import Campaign, is_campaign_path
from ..model.joint_terms import parse_joint_side
from . import identify_checks as checks
from .campaign import run_identify

KIND = "measurement file"


def session_files(args) -> list[str]:
    """The data files of ``identify`` (``DATA`` and the further positionals)."""
    return [args.data, *getattr(args, "more_data", [])]


def _per_file(text, files, name: str, what: str) -> list:
    """``text`` (one value or one per file, comma-separated) as one value per file (None: none given)."""
    if text is None:
        return [None] * len(files)
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) not in (1, len(files)) or not all(parts):
        raise ProblemError(f"{option(name)}: expected one {what} or one per measurement file "
                           f"({len(files)}, comma-separated), got {text!r}")
    return parts * len(files) if len(parts) == 1 else parts


def _sides(text, files) -> list:
    return [None if s is None else parse_joint_side(s, option("--joint-side"))
            for s in _per_file(text, files, "--joint-side", "joint side (motor or link)")]


def _mappings(text, files) -> list:
    if text is None:
        return [None] * len(files)
    parts = _per_file(text, files, "--mapping", "mapping file")
    by_path = {p: load_mapping(p) for p in dict.fromkeys(parts)}
    return [by_path[p] for p in parts]


def session_names(files) -> list[str]:
    """One session name per file: its stem, made a name (see the module docstring)."""
    out = []
    for f in files:
        base = re.sub(r"[^A-Za-z0-9_]", "_", Path(f).stem)[:60] or "session"
        name, k = base, 1
        while name in out:
            k += 1
            name = f"{base}_{k}"
        out.append(name)
    return out


def read_sessions(args, robot) -> Campaign:
    """The campaign of ``identify A.csv B.csv ... --sessions`` (see the module docstring).

    Raises
    ------
    ProblemError, DataError
        One file; a campaign file among them; a file without orientation for ``--measure pose``;
        a bad mapping list; any error of reading a file (one line naming it).
    """
    files = session_files(args)
    for f in files:
        if is_campaign_path(f):
            raise ProblemError(f"{where('campaign file', f)}: --sessions takes measurement CSV files (a campaign "
                               f"names its sessions with 'session:' on its blocks)")
    noise = checks.noise_from_args(args, robot)
    blocks = []
    sides = _sides(getattr(args, "joint_side", None), files)
    for i, (f, m, s) in enumerate(zip(files, _mappings(args.mapping, files), session_names(files))):
        ms = read_measurements_csv(f, robot, m)
        blocks.append(block_from_measurements(measure_type(args.measure), i, f, ms, s, noise, robot, sides[i]))
    if len(files) < 2:  # after reading: a file that cannot be read is named first
        raise ProblemError(f"{option('--sessions')}: needs two or more measurement files (one session each), "
                           f"got one ({files[0]})")
    return Campaign(files[0], blocks, {}, kind=KIND)


def run(args) -> int:
    """``identify ... --sessions``: the checks of the file list, then the campaign fit."""
    files = session_files(args)
    if not args.sessions:
        raise ProblemError(f"{where(KIND, files[1])}: several measurement files need --sessions (one base frame, "
                           f"and tool with --tool, per file)")
    inputs = [*files, args.robot, *(str(args.mapping).split(",") if args.mapping else [])]
    check_output(args.output, [p.strip() for p in inputs])
    return run_identify(args, read=read_sessions)
