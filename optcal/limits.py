"""Upper bounds of every count and size a user can ask for (command options and file fields).

Each keeps one run within the memory and time of a workstation; a larger request is a usage
error (exit status 2) naming the option or field and the maximum, never a MemoryError or a hang
after the work. Documented in docs/safety.md ("Limits"); checked by :func:`optcal.checks.check_count`.
"""
from __future__ import annotations

MAX_TRIALS = 100_000
"""Monte Carlo trials of a study (``trials``, ``run --trials``)."""
MAX_POSES = 20_000
"""Poses of one set: ``analyze --poses``, calibration / validation ``count`` of a problem file."""
MAX_MEASUREMENTS = 1_000_000
"""Data rows of a measurement file (the file itself is at most 256 MiB, :data:`optcal.io_read.MAX_BYTES`)."""
MAX_CANDIDATES = 200_000
"""Candidate poses of a pose design (``design --candidates``, rows of ``design --poses``,
``candidates`` of a problem file)."""
MAX_RANDOM_SETS = 10_000
"""Random pose sets of the ``design`` baseline (``design --random-sets``)."""
MAX_SAMPLES = 100_000
"""Random joint vectors of the ``ur-import`` check (``ur-import --samples``)."""
MAX_ITERATIONS = 100_000
"""Solver iterations (``identify --max-iter``; a problem file's ``iterations`` allows 10000)."""
MAX_LIST = 1_000
"""Entries of a list in a problem file (grid, sweep values, lambda values)."""
MAX_VALUE = 1e9
"""Largest magnitude of a number in a problem file (noise, errors, lambda, bounds), in its units,
as for robot files: larger values overflow the statistics (squares of 1e308 are inf)."""
MAX_SEED = 2**63 - 1
"""Largest random seed."""

